//! The `.tvt` page file: a virtual material's mip pyramid cut into pages, every map sharing one
//! page layout, each page checksummed so that corruption is caught when the page is read, and
//! the header and the index checksummed so that it is caught when the file is opened.
//!
//! Little-endian throughout:
//!
//! | offset | size | field |
//! |---:|---:|---|
//! | 0 | 8 | magic `TSVTPAGE` |
//! | 8 | 4 | version (1) |
//! | 12 | 4, 4 | width, height of level 0 in texels |
//! | 20 | 4 | levels |
//! | 24 | 2, 2 | page payload (128) and border (4) in texels |
//! | 28 | 1 | wrap: 0 repeat, 1 clamp |
//! | 29 | 3 | zero |
//! | 32 | 8 | pages (all levels) |
//! | 40 | 4 × 5 | per map (colour, normal, specular, height): 1 if constant, then its texel |
//! | 60 | 4 | CRC-32 of bytes 0..60 |
//! | 64 | 16 × pages × paged maps | index, page by page in layout order, then map by map: offset (8), CRC-32 (4), length (4) |
//! | … | 4 | CRC-32 of the index |
//! | … | | page data: `PAGE_STORED`² texels a page and map, RGBA8 or 16-bit height |

use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result, anyhow, bail};

use super::layout::{PAGE_BORDER, PAGE_PAYLOAD, PageId, VtLayout, Wrap};
use super::source::{MAPS, PageData, PageSource, page_bytes};

const MAGIC: &[u8; 8] = b"TSVTPAGE";
pub const VERSION: u32 = 1;
const HEADER_BYTES: usize = 64;
const ENTRY_BYTES: usize = 16;
/// Opening a file reads its whole index; a header asking for more than this is refused rather
/// than allocated.
const MAX_INDEX_BYTES: u64 = 1 << 30;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Entry {
    offset: u64,
    crc: u32,
    length: u32,
}

fn header_bytes(layout: &VtLayout, constants: &[Option<[u8; 4]>; 4]) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    h[0..8].copy_from_slice(MAGIC);
    h[8..12].copy_from_slice(&VERSION.to_le_bytes());
    h[12..16].copy_from_slice(&layout.width.to_le_bytes());
    h[16..20].copy_from_slice(&layout.height.to_le_bytes());
    h[20..24].copy_from_slice(&layout.levels.to_le_bytes());
    h[24..26].copy_from_slice(&(PAGE_PAYLOAD as u16).to_le_bytes());
    h[26..28].copy_from_slice(&(PAGE_BORDER as u16).to_le_bytes());
    h[28] = match layout.wrap {
        Wrap::Repeat => 0,
        Wrap::Clamp => 1,
    };
    h[32..40].copy_from_slice(&layout.page_count().to_le_bytes());
    for (i, c) in constants.iter().enumerate() {
        if let Some(t) = c {
            h[40 + 5 * i] = 1;
            h[41 + 5 * i..45 + 5 * i].copy_from_slice(t);
        }
    }
    let crc = crc32fast::hash(&h[..60]);
    h[60..64].copy_from_slice(&crc.to_le_bytes());
    h
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// What a page file is read from: the file, or its bytes in memory.
trait Backing: Read + Seek + Send {}
impl<T: Read + Seek + Send> Backing for T {}

/// An open page file. Pages are read with positioned reads under a lock, so several streaming
/// threads can share it.
pub struct PageFile {
    path: PathBuf,
    file: Mutex<Box<dyn Backing>>,
    layout: VtLayout,
    constants: [Option<[u8; 4]>; 4],
    /// Which maps have pages, in `MAPS` order.
    paged: Vec<usize>,
    index: Vec<Entry>,
}

impl PageFile {
    pub fn open(path: &Path) -> Result<Self> {
        let fail = |what: String| anyhow!("{}: {what}", path.display());
        let file = File::open(path).map_err(|e| fail(format!("cannot open page file: {e}")))?;
        let file_len = file.metadata().map_err(|e| fail(format!("cannot read: {e}")))?.len();
        Self::from_backing(Box::new(file), file_len, path)
    }

    /// [`open`](Self::open) on the bytes of a page file in memory; `path` names them in
    /// messages.
    pub fn from_bytes(bytes: Vec<u8>, path: &Path) -> Result<Self> {
        let len = bytes.len() as u64;
        Self::from_backing(Box::new(std::io::Cursor::new(bytes)), len, path)
    }

    /// Checks the header and the index of `file_len` bytes read from `file`'s start. Nothing
    /// is allocated by what the header claims until the claim is checked against the file's
    /// length and [`MAX_INDEX_BYTES`].
    fn from_backing(mut file: Box<dyn Backing>, file_len: u64, path: &Path) -> Result<Self> {
        let fail = |what: String| anyhow!("{}: {what}", path.display());
        let mut h = [0u8; HEADER_BYTES];
        if file_len < HEADER_BYTES as u64 {
            return Err(fail(format!("truncated page file: {file_len} bytes, shorter than its header")));
        }
        file.read_exact(&mut h).map_err(|e| fail(format!("cannot read the header: {e}")))?;
        let header = Header::parse(&h).map_err(fail)?;
        let index = header.read_index(file.as_mut(), file_len).map_err(fail)?;
        let Header { layout, constants, paged } = header;
        Ok(Self { path: path.to_path_buf(), file: Mutex::new(file), layout, constants, paged, index })
    }
}

/// What a page file's header says, checked.
struct Header {
    layout: VtLayout,
    constants: [Option<[u8; 4]>; 4],
    /// The maps that have pages, in `MAPS` order.
    paged: Vec<usize>,
}

impl Header {
    fn parse(h: &[u8; HEADER_BYTES]) -> std::result::Result<Self, String> {
        if &h[0..8] != MAGIC {
            return Err("not a tessera page file (wrong magic)".into());
        }
        let version = u32_at(h, 8);
        if version != VERSION {
            return Err(format!("page file version {version}; this tessera reads version {VERSION}"));
        }
        if crc32fast::hash(&h[..60]) != u32_at(h, 60) {
            return Err("corrupt page file: header checksum mismatch".into());
        }
        let (payload, border) = (u16::from_le_bytes([h[24], h[25]]), u16::from_le_bytes([h[26], h[27]]));
        if u32::from(payload) != PAGE_PAYLOAD || u32::from(border) != PAGE_BORDER {
            return Err(format!("pages of {payload}+{border} texels; this tessera reads {PAGE_PAYLOAD}+{PAGE_BORDER}"));
        }
        let wrap = match h[28] {
            0 => Wrap::Repeat,
            1 => Wrap::Clamp,
            w => return Err(format!("corrupt page file: unknown wrap mode {w}")),
        };
        let layout = VtLayout::new(u32_at(h, 12), u32_at(h, 16), wrap).map_err(|e| format!("{e}"))?;
        if layout.levels != u32_at(h, 20) || layout.page_count() != u64_at(h, 32) {
            return Err("corrupt page file: levels or page count do not match its size".into());
        }
        let constants =
            [0, 1, 2, 3].map(|i| (h[40 + 5 * i] != 0).then(|| h[41 + 5 * i..45 + 5 * i].try_into().unwrap()));
        let paged: Vec<usize> = (0..4).filter(|&i| constants[i].is_none()).collect();
        // A source's layout is its largest map's size, and a map is constant only at 1×1: a
        // file of constants only is 1×1. A larger one is damage that would claim any number of
        // pages (each of them empty) from 64 bytes.
        if paged.is_empty() && (layout.width, layout.height) != (1, 1) {
            return Err(format!(
                "corrupt page file: every map is constant, but its size is {}×{}",
                layout.width, layout.height
            ));
        }
        Ok(Self { layout, constants, paged })
    }

    /// The index that follows the header in a file of `file_len` bytes, each entry checked
    /// against the file's length. Nothing is allocated until the index's size is checked
    /// against the file and [`MAX_INDEX_BYTES`].
    fn read_index(&self, file: &mut dyn Backing, file_len: u64) -> std::result::Result<Vec<Entry>, String> {
        let (layout, paged) = (&self.layout, &self.paged);
        let entries = layout.page_count() * paged.len() as u64;
        let index_bytes = entries * ENTRY_BYTES as u64;
        if index_bytes > MAX_INDEX_BYTES {
            let data: u64 = paged.iter().map(|&m| page_bytes(MAPS[m]) as u64).sum::<u64>() * layout.page_count();
            return Err(format!(
                "a {}×{} page file needs a page index of {index_bytes} bytes ({} pages, {:.1} TB of page data), \
                 larger than the {MAX_INDEX_BYTES} bytes this tessera reads",
                layout.width,
                layout.height,
                layout.page_count(),
                data as f64 / 1e12
            ));
        }
        if HEADER_BYTES as u64 + index_bytes + 4 > file_len {
            return Err(format!("truncated page file: {file_len} bytes, shorter than its index"));
        }
        let mut raw = vec![0u8; index_bytes as usize + 4];
        file.read_exact(&mut raw).map_err(|e| format!("cannot read the index: {e}"))?;
        let (body, crc) = raw.split_at(index_bytes as usize);
        if crc32fast::hash(body) != u32_at(crc, 0) {
            return Err("corrupt page file: index checksum mismatch".into());
        }
        let index: Vec<Entry> = body
            .chunks_exact(ENTRY_BYTES)
            .map(|e| Entry { offset: u64_at(e, 0), crc: u32_at(e, 8), length: u32_at(e, 12) })
            .collect();
        for (n, e) in index.iter().enumerate() {
            let kind = MAPS[paged[n % paged.len()]];
            if e.length as usize != page_bytes(kind) {
                return Err(format!("corrupt page file: index entry {n} has length {}", e.length));
            }
            if e.offset.checked_add(u64::from(e.length)).is_none_or(|end| end > file_len) {
                return Err(format!(
                    "truncated page file: {file_len} bytes, but page data reaches {}",
                    e.offset.saturating_add(u64::from(e.length))
                ));
            }
        }
        Ok(index)
    }
}

impl PageSource for PageFile {
    fn layout(&self) -> &VtLayout {
        &self.layout
    }

    fn constants(&self) -> [Option<[u8; 4]>; 4] {
        self.constants
    }

    fn page(&self, page: PageId) -> Result<PageData> {
        if !self.layout.contains(page) {
            bail!("{}: no page {page:?}", self.path.display());
        }
        let first = self.layout.page_index(page) as usize * self.paged.len();
        let mut maps: [Option<Vec<u8>>; 4] = Default::default();
        for (k, &m) in self.paged.iter().enumerate() {
            let e = self.index[first + k];
            let mut bytes = vec![0u8; e.length as usize];
            {
                let mut f = self.file.lock().map_err(|_| anyhow!("{}: reader poisoned", self.path.display()))?;
                f.seek(SeekFrom::Start(e.offset))
                    .and_then(|_| f.read_exact(&mut bytes))
                    .with_context(|| format!("{}: cannot read page {page:?}", self.path.display()))?;
            }
            if crc32fast::hash(&bytes) != e.crc {
                bail!(
                    "{}: corrupt page file: page (level {}, {}, {}) of the {} map fails its checksum",
                    self.path.display(),
                    page.level,
                    page.x,
                    page.y,
                    MAPS[m].label()
                );
            }
            maps[m] = Some(bytes);
        }
        Ok(PageData { maps })
    }

    fn describe(&self) -> String {
        format!("page file {} ({}×{})", self.path.display(), self.layout.width, self.layout.height)
    }
}

/// Writes every page of `source` to `path` ([`PageWriter`]). Pages are made by `threads`
/// workers a batch at a time and written in order: memory stays at one batch plus the index.
pub fn write(source: &dyn PageSource, path: &Path, threads: usize, mut progress: impl FnMut(u64)) -> Result<()> {
    let layout = source.layout().clone();
    let mut writer = PageWriter::create(path, &layout, source.constants())?;
    let pages: Vec<PageId> = layout.pages().collect();
    let threads = threads.max(1);
    for batch in pages.chunks(threads * 4) {
        let made: Vec<Result<PageData>> = std::thread::scope(|s| {
            let workers: Vec<_> = (0..threads)
                .map(|t| {
                    s.spawn(move || batch.iter().skip(t).step_by(threads).map(|&p| source.page(p)).collect::<Vec<_>>())
                })
                .collect();
            let mut per_worker: Vec<std::vec::IntoIter<Result<PageData>>> =
                workers.into_iter().map(|w| w.join().expect("page worker panicked").into_iter()).collect();
            (0..batch.len()).map(|i| per_worker[i % threads].next().expect("one result per page")).collect()
        });
        for (&page, data) in batch.iter().zip(made) {
            writer.add(page, &data?).map_err(|e| anyhow!("{}: {e:#}", source.describe()))?;
            progress(1);
        }
    }
    writer.finish()
}

/// A page file being written, pages in any order: each page's data is appended as it comes and
/// its index entry kept in its place, so a streaming bake can finish a coarse level before a
/// fine one. Everything goes to `NAME.tvt.partial`, renamed when [`finish`](Self::finish) has
/// written the index; a writer dropped before that (an error on the way) removes the partial
/// file, so a failed bake leaves nothing that looks like a page file.
pub struct PageWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    layout: VtLayout,
    /// Which maps have pages, in `MAPS` order.
    paged: Vec<usize>,
    index: Vec<Option<Entry>>,
    offset: u64,
    /// Renamed into place: the partial file is gone.
    done: bool,
}

impl PageWriter {
    pub fn create(path: &Path, layout: &VtLayout, constants: [Option<[u8; 4]>; 4]) -> Result<Self> {
        let paged: Vec<usize> = (0..4).filter(|&i| constants[i].is_none()).collect();
        let entries = layout.page_count() * paged.len() as u64;
        let index_bytes = entries * ENTRY_BYTES as u64;
        if index_bytes > MAX_INDEX_BYTES {
            bail!(
                "{}: a {}×{} page file's index would exceed {MAX_INDEX_BYTES} bytes",
                path.display(),
                layout.width,
                layout.height
            );
        }
        let tmp = path.with_extension("tvt.partial");
        let file = File::create(&tmp).map_err(|e| anyhow!("{}: cannot write: {e}", tmp.display()))?;
        let mut writer = Self {
            path: path.to_path_buf(),
            tmp,
            out: Some(BufWriter::with_capacity(1 << 20, file)),
            layout: layout.clone(),
            paged,
            index: vec![None; entries as usize],
            offset: HEADER_BYTES as u64 + index_bytes + 4,
            done: false,
        };
        let header = header_bytes(layout, &constants);
        writer.write_at_end(&header)?;
        writer.write_at_end(&vec![0u8; index_bytes as usize + 4])?;
        Ok(writer)
    }

    fn fail(&self, e: std::io::Error) -> anyhow::Error {
        anyhow!("{}: cannot write: {e}", self.tmp.display())
    }

    fn write_at_end(&mut self, bytes: &[u8]) -> Result<()> {
        let out = self.out.as_mut().expect("open until finished");
        out.write_all(bytes).map_err(|e| anyhow!("{}: cannot write: {e}", self.tmp.display()))
    }

    /// Appends one page's data (every paged map) and notes where it went.
    pub fn add(&mut self, page: PageId, data: &PageData) -> Result<()> {
        if !self.layout.contains(page) {
            bail!("no page {page:?} in a {}×{} page file", self.layout.width, self.layout.height);
        }
        let first = self.layout.page_index(page) as usize * self.paged.len();
        for k in 0..self.paged.len() {
            let m = self.paged[k];
            let bytes =
                data.maps[m].as_deref().ok_or_else(|| anyhow!("no {} data for page {page:?}", MAPS[m].label()))?;
            if bytes.len() != page_bytes(MAPS[m]) {
                bail!("a {} page of {} bytes, not {}", MAPS[m].label(), bytes.len(), page_bytes(MAPS[m]));
            }
            if self.index[first + k].is_some() {
                bail!("page {page:?} given twice");
            }
            self.write_at_end(bytes)?;
            self.index[first + k] =
                Some(Entry { offset: self.offset, crc: crc32fast::hash(bytes), length: bytes.len() as u32 });
            self.offset += bytes.len() as u64;
        }
        Ok(())
    }

    /// Writes the index (every page must have been added), syncs and renames the file into
    /// place.
    pub fn finish(mut self) -> Result<()> {
        let mut body = Vec::with_capacity(self.index.len() * ENTRY_BYTES + 4);
        for (n, e) in self.index.iter().enumerate() {
            let Some(e) = e else {
                bail!("{}: page {} of the index was never written", self.path.display(), n / self.paged.len().max(1));
            };
            body.extend_from_slice(&e.offset.to_le_bytes());
            body.extend_from_slice(&e.crc.to_le_bytes());
            body.extend_from_slice(&e.length.to_le_bytes());
        }
        body.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
        let mut out = self.out.take().expect("open until finished");
        out.seek(SeekFrom::Start(HEADER_BYTES as u64)).map_err(|e| self.fail(e))?;
        out.write_all(&body).map_err(|e| self.fail(e))?;
        let file = out.into_inner().map_err(|e| self.fail(e.into_error()))?;
        file.sync_all().map_err(|e| self.fail(e))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path)
            .with_context(|| format!("{}: cannot move the finished bake here", self.path.display()))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for PageWriter {
    fn drop(&mut self) {
        if !self.done {
            drop(self.out.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{MapKind, TextureData};
    use crate::vt::source::MemorySource;

    /// Colour, normal, specular and height maps of a `w` × `h` test material.
    fn maps(w: u32, h: u32) -> [TextureData; 4] {
        let color: Vec<u8> =
            (0..w * h).flat_map(|i| [(i % 251) as u8, (i / 7 % 253) as u8, (i % 13) as u8, 255]).collect();
        let height: Vec<u8> = (0..w * h).flat_map(|i| ((i * 37 % 65521) as u16).to_le_bytes()).collect();
        [
            TextureData::with_mips(MapKind::Color, w, h, color),
            TextureData::constant_rgba(MapKind::Normal, [128, 128, 255, 255]),
            TextureData::constant_rgba(MapKind::Specular, [40, 40, 40, 255]),
            TextureData::with_mips(MapKind::Height, w, h, height),
        ]
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("tessera-pagefile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    fn baked(name: &str) -> (MemorySource, PathBuf) {
        let src = MemorySource::new("test", maps(300, 170).each_ref(), Wrap::Repeat).unwrap();
        let path = temp(name);
        write(&src, &path, 2, |_| {}).unwrap();
        (src, path)
    }

    #[test]
    fn every_page_reads_back_as_baked() {
        let (src, path) = baked("roundtrip.tvt");
        let file = PageFile::open(&path).unwrap();
        assert_eq!(file.layout(), src.layout());
        assert_eq!(file.constants(), src.constants());
        assert_eq!(file.constants()[1], Some([128, 128, 255, 255]));
        for p in src.layout().pages() {
            assert_eq!(file.page(p).unwrap(), src.page(p).unwrap(), "{p:?}");
        }
        assert!(!path.with_extension("tvt.partial").exists());
    }

    fn expect_open_error(bytes: &[u8], name: &str, want: &str) {
        let path = temp(name);
        std::fs::write(&path, bytes).unwrap();
        let err = format!("{:#}", PageFile::open(&path).err().unwrap_or_else(|| panic!("{name} opened")));
        assert!(err.contains(want) && err.contains(&path.display().to_string()), "{name}: {err}");
    }

    #[test]
    fn damaged_headers_and_indices_are_caught_when_opened() {
        let (_, path) = baked("damage.tvt");
        let good = std::fs::read(&path).unwrap();
        expect_open_error(&good[..good.len() - 1], "short.tvt", "truncated");
        expect_open_error(&good[..40], "tiny.tvt", "truncated");
        expect_open_error(&good[..200], "noindex.tvt", "truncated");
        let mut b = good.clone();
        b[0] = b'X';
        expect_open_error(&b, "magic.tvt", "wrong magic");
        let mut b = good.clone();
        b[8] = 9;
        expect_open_error(&b, "version.tvt", "version 9");
        let mut b = good.clone();
        b[13] ^= 1;
        expect_open_error(&b, "header.tvt", "header checksum");
        let mut b = good.clone();
        b[HEADER_BYTES + 3] ^= 0x10;
        expect_open_error(&b, "index.tvt", "index checksum");
        expect_open_error(
            b"hello, not a page file at all; long enough to hold a header, really it is",
            "text.tvt",
            "wrong magic",
        );
    }

    #[test]
    fn bytes_in_memory_open_as_the_file_does() {
        let (src, path) = baked("memory.tvt");
        let file = PageFile::from_bytes(std::fs::read(&path).unwrap(), &path).unwrap();
        assert_eq!(file.layout(), src.layout());
        for p in src.layout().pages() {
            assert_eq!(file.page(p).unwrap(), src.page(p).unwrap(), "{p:?}");
        }
    }

    #[test]
    fn a_header_claiming_terabytes_is_refused_before_its_index_is_read() {
        let layout = VtLayout::new(1 << 20, 1 << 20, Wrap::Repeat).unwrap();
        let header = header_bytes(&layout, &[None; 4]);
        let err = format!("{:#}", PageFile::from_bytes(header.to_vec(), Path::new("huge.tvt")).err().unwrap());
        assert!(
            err.contains("huge.tvt") && err.contains("1048576×1048576") && err.contains("TB of page data"),
            "{err}"
        );
    }

    #[test]
    fn a_file_of_constants_only_must_be_one_texel() {
        // Found by fuzzing (tests/fuzz_regressions/page_file/timeout-constants-only-1048576-square.tvt):
        // 64 bytes opened as 89 million empty pages.
        let layout = VtLayout::new(1 << 20, 1 << 20, Wrap::Repeat).unwrap();
        let constant = Some([1, 2, 3, 4]);
        let header = header_bytes(&layout, &[constant; 4]);
        let mut bytes = header.to_vec();
        bytes.extend_from_slice(&crc32fast::hash(&[]).to_le_bytes());
        let err = format!("{:#}", PageFile::from_bytes(bytes, Path::new("flat.tvt")).err().unwrap());
        assert!(err.contains("every map is constant") && err.contains("1048576×1048576"), "{err}");
        let one = VtLayout::new(1, 1, Wrap::Repeat).unwrap();
        let mut bytes = header_bytes(&one, &[constant; 4]).to_vec();
        bytes.extend_from_slice(&crc32fast::hash(&[]).to_le_bytes());
        assert!(PageFile::from_bytes(bytes, Path::new("flat.tvt")).is_ok());
    }

    #[test]
    fn a_flipped_byte_in_a_page_is_caught_when_that_page_is_read() {
        let (src, path) = baked("flip.tvt");
        let mut b = std::fs::read(&path).unwrap();
        let n = b.len();
        b[n - 10] ^= 0x40;
        std::fs::write(&path, &b).unwrap();
        let file = PageFile::open(&path).unwrap();
        let last = src.layout().pages().last().unwrap();
        let err = format!("{:#}", file.page(last).unwrap_err());
        assert!(err.contains("checksum") && err.contains("height"), "{err}");
        let first = src.layout().pages().next().unwrap();
        assert!(file.page(first).is_ok());
    }
}

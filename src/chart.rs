//! Pictures tessera draws besides frames: text on an image (the gallery's labels) and the
//! benchmark's scatter plot, with plotters, in egui's bundled font (Ubuntu Light), so that no
//! system font is needed.

use std::sync::OnceLock;

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::FontStyle;

/// The family every text is drawn in, once [`font`] has registered it.
const FAMILY: &str = "sans-serif";

/// Registers the bundled font under [`FAMILY`] (once); an error if its bytes do not parse.
fn font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT).is_ok()
    });
    if ok { Ok(()) } else { Err(anyhow!("the bundled font (Ubuntu Light) does not parse")) }
}

fn drawing_error(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing a chart: {e}")
}

/// Writes `lines` onto `image`, the first line's top-left corner at `at`, each `size` pixels
/// high, in `color` (8-bit sRGB).
pub fn draw_text(
    image: &mut image::RgbImage,
    at: (i32, i32),
    lines: &[impl AsRef<str>],
    size: u32,
    color: [u8; 3],
) -> Result<()> {
    font()?;
    let (w, h) = image.dimensions();
    let root = BitMapBackend::with_buffer(image.as_mut(), (w, h)).into_drawing_area();
    let style = (FAMILY, size as f64).into_font().color(&RGBColor(color[0], color[1], color[2]));
    for (i, line) in lines.iter().enumerate() {
        let y = at.1 + i as i32 * (size as i32 + size as i32 / 4);
        root.draw(&Text::new(line.as_ref(), (at.0, y), style.clone())).map_err(drawing_error)?;
    }
    root.present().map_err(drawing_error)
}

/// One point of a scatter plot, with the label drawn beside it.
#[derive(Clone, Debug)]
pub struct ScatterPoint {
    pub x: f64,
    pub y: f64,
    pub label: String,
}

/// Points drawn in one colour, named in the legend.
#[derive(Clone, Debug)]
pub struct ScatterSeries {
    pub name: String,
    pub points: Vec<ScatterPoint>,
}

/// A scatter plot: a logarithmic x axis (costs span orders of magnitude) and a linear y axis
/// from 0.
pub struct Scatter<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [ScatterSeries],
}

/// A tick's value with two significant digits at most (a log axis reaches from 0.5 to 5000).
fn tick(v: f64) -> String {
    let digits = (1 - v.abs().max(1e-9).log10().floor() as i32).clamp(0, 3) as usize;
    format!("{v:.digits$}")
}

/// Vertical offsets of neighbouring labels, so that points close together stay readable.
const LABEL_OFFSETS: [i32; 3] = [-16, 2, -30];

impl Scatter<'_> {
    /// The plot as a `width`×`height` picture.
    pub fn draw(&self, (width, height): (u32, u32)) -> Result<image::RgbImage> {
        font()?;
        let points = || self.series.iter().flat_map(|s| &s.points);
        let (x_lo, x_hi) = points().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p.x), hi.max(p.x)));
        let y_hi = points().fold(0.0f64, |hi, p| hi.max(p.y));
        if !(x_lo > 0.0 && x_lo <= x_hi && x_hi.is_finite()) {
            return Err(anyhow!("a scatter plot needs points with positive x"));
        }
        let mut image = image::RgbImage::new(width, height);
        {
            let root = BitMapBackend::with_buffer(image.as_mut(), (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(drawing_error)?;
            let mut chart = ChartBuilder::on(&root)
                .caption(self.title, (FAMILY, 20))
                .margin(16)
                .x_label_area_size(44)
                .y_label_area_size(60)
                // Room on the right for the last point's label.
                .build_cartesian_2d((x_lo / 1.5..x_hi * 4.0).log_scale(), 0.0..y_hi * 1.15 + 1e-6)
                .map_err(drawing_error)?;
            chart
                .configure_mesh()
                .x_desc(self.x_label)
                .x_labels(8)
                .x_label_formatter(&|v| tick(*v))
                .light_line_style(RGBColor(235, 235, 235))
                .y_desc(self.y_label)
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 15))
                .draw()
                .map_err(drawing_error)?;
            for (i, series) in self.series.iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let marks = series.points.iter().enumerate().map(move |(j, p)| {
                    EmptyElement::at((p.x, p.y))
                        + Circle::new((0, 0), 4, color.filled())
                        + Text::new(p.label.clone(), (7, LABEL_OFFSETS[j % LABEL_OFFSETS.len()]), (FAMILY, 13))
                });
                chart
                    .draw_series(marks)
                    .map_err(drawing_error)?
                    .label(series.name.as_str())
                    .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
            }
            chart
                .configure_series_labels()
                .label_font((FAMILY, 14))
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .draw()
                .map_err(drawing_error)?;
            root.present().map_err(drawing_error)?;
        }
        Ok(image)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pixels of `image` in `rect` (x, y, w, h) that are not `background`.
    fn inked(image: &image::RgbImage, (x, y, w, h): (u32, u32, u32, u32), background: [u8; 3]) -> usize {
        (y..y + h)
            .flat_map(|py| (x..x + w).map(move |px| (px, py)))
            .filter(|&(px, py)| image.get_pixel(px, py).0 != background)
            .count()
    }

    #[test]
    fn text_lands_where_it_is_put_and_nowhere_else() {
        let mut image = image::RgbImage::new(200, 60);
        draw_text(&mut image, (10, 10), &["gltf · pom", "1.25 ms"], 14, [255, 255, 255]).unwrap();
        assert!(inked(&image, (8, 8, 120, 40), [0; 3]) > 50, "no text drawn");
        assert_eq!(inked(&image, (140, 0, 60, 60), [0; 3]), 0, "text beyond its lines");
        assert_eq!(inked(&image, (0, 45, 200, 15), [0; 3]), 0, "text below its two lines");
    }

    #[test]
    fn a_scatter_plot_marks_each_point_in_its_series_colour() {
        let point = |x, y, label: &str| ScatterPoint { x, y, label: label.into() };
        let series = [
            ScatterSeries {
                name: "sphere".into(),
                points: vec![point(2.0, 0.3, "normal-map"), point(60.0, 0.05, "pom")],
            },
            ScatterSeries { name: "cylinder".into(), points: vec![point(5.0, 0.2, "flat")] },
        ];
        let chart = Scatter { title: "cost and quality", x_label: "ms", y_label: "FLIP", series: &series };
        let image = chart.draw((640, 400)).unwrap();
        let colour = |i: usize| {
            let c = Palette99::pick(i).to_rgba();
            [c.0, c.1, c.2]
        };
        for (i, expected) in [(0, 3), (1, 2)] {
            // Two marks and the legend's for the sphere, one and the legend's for the cylinder.
            let n = image.pixels().filter(|p| p.0 == colour(i)).count();
            assert!(n >= expected * 30, "series {i}: {n} pixels of its colour");
        }
        let empty = Scatter { series: &[], ..chart };
        assert!(empty.draw((640, 400)).is_err(), "a plot of no points");
    }
}

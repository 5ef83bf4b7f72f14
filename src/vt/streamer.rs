//! Background page loading: worker threads read or make pages from a [`PageSource`] while the
//! render thread only hands out requests and picks up finished pages, never waiting on either.

use std::collections::HashSet;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Result;

use super::layout::PageId;
use super::source::{PageData, PageSource};

pub type Loaded = (PageId, Result<PageData>);

pub struct Streamer {
    requests: Option<Sender<PageId>>,
    done: Receiver<Loaded>,
    in_flight: HashSet<PageId>,
    workers: Vec<JoinHandle<()>>,
}

impl Streamer {
    pub fn new(source: Arc<dyn PageSource>, threads: usize) -> Self {
        let (requests, queue) = channel::<PageId>();
        let (finished, done) = channel::<Loaded>();
        let queue = Arc::new(Mutex::new(queue));
        let workers = (0..threads.max(1))
            .map(|i| {
                let (queue, finished, source) = (queue.clone(), finished.clone(), source.clone());
                std::thread::Builder::new()
                    .name(format!("vt-loader-{i}"))
                    .spawn(move || {
                        loop {
                            // The lock is held only to take one request.
                            let next = queue.lock().map(|q| q.recv());
                            let Ok(Ok(page)) = next else { return };
                            if finished.send((page, source.page(page))).is_err() {
                                return;
                            }
                        }
                    })
                    .expect("spawn a page loader thread")
            })
            .collect();
        Self { requests: Some(requests), done, in_flight: HashSet::new(), workers }
    }

    /// Queues a page unless it is already on its way; returns whether it was queued.
    pub fn request(&mut self, page: PageId) -> bool {
        if !self.in_flight.insert(page) {
            return false;
        }
        self.requests.as_ref().is_some_and(|r| r.send(page).is_ok())
    }

    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }

    pub fn is_in_flight(&self, page: PageId) -> bool {
        self.in_flight.contains(&page)
    }

    /// Finished pages, at most `max`, without waiting; with `wait`, waits up to that long for
    /// the first one when none is ready and some are in flight.
    pub fn finished(&mut self, max: usize, wait: Option<Duration>) -> Vec<Loaded> {
        let mut out = Vec::new();
        let deadline = wait.map(|w| Instant::now() + w);
        while out.len() < max {
            let next = match deadline {
                Some(d) if out.is_empty() && !self.in_flight.is_empty() => {
                    self.done.recv_timeout(d.saturating_duration_since(Instant::now())).ok()
                }
                _ => self.done.try_recv().ok(),
            };
            let Some(loaded) = next else { break };
            self.in_flight.remove(&loaded.0);
            out.push(loaded);
        }
        out
    }
}

impl Drop for Streamer {
    fn drop(&mut self) {
        // Closing the request channel ends every worker after its current page.
        self.requests = None;
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vt::procedural::ProceduralRock;

    #[test]
    fn pages_come_back_once_each_from_the_workers() {
        let source: Arc<dyn PageSource> = Arc::new(ProceduralRock::new(1024, 3).unwrap());
        let mut s = Streamer::new(source.clone(), 2);
        let pages: Vec<PageId> = source.layout().pages().take(6).collect();
        for &p in &pages {
            assert!(s.request(p));
        }
        assert!(!s.request(pages[0]), "a page in flight is not queued twice");
        let mut got = Vec::new();
        for _ in 0..pages.len() {
            got.extend(s.finished(16, Some(Duration::from_secs(30))));
        }
        assert_eq!(got.len(), pages.len());
        assert_eq!(s.in_flight(), 0);
        for (p, data) in got {
            assert_eq!(data.unwrap(), source.page(p).unwrap());
        }
    }
}

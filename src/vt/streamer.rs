//! Background page loading: worker threads read or make pages from a [`PageSource`] while the
//! render thread only hands out requests and picks up finished pages, never waiting on either.
//!
//! The queue is replaced every frame by that frame's plan (most wanted first), so a page the
//! camera has left behind is dropped before a worker spends time on it, and the pages wanted
//! now never wait behind a backlog of stale ones.

use std::collections::HashSet;
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Result;

use super::layout::PageId;
use super::source::{PageData, PageSource};

pub type Loaded = (PageId, Result<PageData>);

#[derive(Default)]
struct Queue {
    /// Waiting pages, most wanted first.
    waiting: Vec<PageId>,
    /// Pages a worker has taken.
    working: HashSet<PageId>,
    closed: bool,
}

pub struct Streamer {
    shared: Arc<(Mutex<Queue>, Condvar)>,
    done: Receiver<Loaded>,
    workers: Vec<JoinHandle<()>>,
}

impl Streamer {
    pub fn new(source: Arc<dyn PageSource>, threads: usize) -> Self {
        let shared = Arc::new((Mutex::new(Queue::default()), Condvar::new()));
        let (finished, done) = channel::<Loaded>();
        let workers = (0..threads.max(1))
            .map(|i| {
                let (shared, finished, source) = (shared.clone(), finished.clone(), source.clone());
                std::thread::Builder::new()
                    .name(format!("vt-loader-{i}"))
                    .spawn(move || {
                        loop {
                            let page = {
                                let (lock, ready) = &*shared;
                                let Ok(mut q) = lock.lock() else { return };
                                loop {
                                    if q.closed {
                                        return;
                                    }
                                    if !q.waiting.is_empty() {
                                        let page = q.waiting.remove(0);
                                        q.working.insert(page);
                                        break page;
                                    }
                                    q = match ready.wait(q) {
                                        Ok(q) => q,
                                        Err(_) => return,
                                    };
                                }
                            };
                            if finished.send((page, source.page(page))).is_err() {
                                return;
                            }
                        }
                    })
                    .expect("spawn a page loader thread")
            })
            .collect();
        Self { shared, done, workers }
    }

    /// Replaces the waiting pages by `plan` (most wanted first), leaving out pages a worker
    /// already has. Returns the pages that are newly waiting.
    pub fn replace_queue(&mut self, plan: &[PageId]) -> Vec<PageId> {
        let (lock, ready) = &*self.shared;
        let Ok(mut q) = lock.lock() else { return Vec::new() };
        let before: HashSet<PageId> = q.waiting.iter().copied().collect();
        let plan: Vec<PageId> = plan.iter().copied().filter(|p| !q.working.contains(p)).collect();
        let new = plan.iter().copied().filter(|p| !before.contains(p)).collect();
        q.waiting = plan;
        ready.notify_all();
        new
    }

    /// Pages waiting or being made.
    pub fn in_flight(&self) -> usize {
        self.shared.0.lock().map_or(0, |q| q.waiting.len() + q.working.len())
    }

    pub fn is_waiting(&self, page: PageId) -> bool {
        self.shared.0.lock().is_ok_and(|q| q.waiting.contains(&page) || q.working.contains(&page))
    }

    /// Finished pages, at most `max`, without waiting; with `wait`, waits up to that long for
    /// the first one when none is ready and some are in flight.
    pub fn finished(&mut self, max: usize, wait: Option<Duration>) -> Vec<Loaded> {
        let mut out = Vec::new();
        let deadline = wait.map(|w| Instant::now() + w);
        while out.len() < max {
            let next = match deadline {
                Some(d) if out.is_empty() && self.in_flight() > 0 => {
                    self.done.recv_timeout(d.saturating_duration_since(Instant::now())).ok()
                }
                _ => self.done.try_recv().ok(),
            };
            let Some(loaded) = next else { break };
            if let Ok(mut q) = self.shared.0.lock() {
                q.working.remove(&loaded.0);
            }
            out.push(loaded);
        }
        out
    }
}

impl Drop for Streamer {
    fn drop(&mut self) {
        // Workers finish the page in hand and stop.
        if let Ok(mut q) = self.shared.0.lock() {
            q.closed = true;
        }
        self.shared.1.notify_all();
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
        assert_eq!(s.replace_queue(&pages).len(), pages.len());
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

    #[test]
    fn a_new_plan_drops_pages_no_longer_wanted() {
        let source: Arc<dyn PageSource> = Arc::new(ProceduralRock::new(1 << 17, 3).unwrap());
        let mut s = Streamer::new(source.clone(), 1);
        let pages: Vec<PageId> = source.layout().pages().take(40).collect();
        s.replace_queue(&pages);
        let kept = &pages[..2];
        s.replace_queue(kept);
        let mut got = Vec::new();
        for _ in 0..4 {
            got.extend(s.finished(64, Some(Duration::from_secs(30))));
        }
        // The pages a worker had already taken may come too, but not the 38 dropped ones.
        assert!(got.len() <= 4, "{} pages came back", got.len());
        assert!(kept.iter().all(|k| got.iter().any(|(p, _)| p == k)));
        assert_eq!(s.in_flight(), 0);
    }
}

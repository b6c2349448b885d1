//! The worker's picture writer: each case's picture is kept (its digest,
//! the PNG in `pictures/`, bless's link in `actual/`) on one thread that
//! lives as long as the worker, while the case is compared on the worker's
//! own. A thread started per case cost about 0.13 ms of the 1 ms a case's
//! comparison takes on a 2-vCPU VM, and the result waited for it.

use crate::gate::compare::{self, ImageFileError};
use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;

/// What became of a picture.
pub struct Kept {
    /// What the parent's equivalence check compares.
    pub digest: String,
    pub saved: Result<(), ImageFileError>,
    /// Bless's copy, for a canonical case.
    pub linked: Option<Result<(), ImageFileError>>,
}

struct Job {
    picture: Arc<RgbaImage>,
    path: PathBuf,
    for_bless: Option<PathBuf>,
    reply: Sender<Kept>,
}

#[derive(Default)]
pub struct Saver {
    jobs: Option<Sender<Job>>,
}

/// A picture being kept; [`Pending::wait`] gives the outcome.
pub struct Pending(Receiver<Kept>);

impl Pending {
    /// `None` if the writing thread panicked.
    pub fn wait(self) -> Option<Kept> {
        self.0.recv().ok()
    }
}

impl Saver {
    /// Starts keeping `picture` at `path`, and for bless at `for_bless`.
    pub fn keep(
        &mut self,
        picture: Arc<RgbaImage>,
        path: PathBuf,
        for_bless: Option<PathBuf>,
    ) -> Pending {
        let (reply, answer) = mpsc::channel();
        let mut job = Job {
            picture,
            path,
            for_bless,
            reply,
        };
        // A writer that panicked on an earlier picture is gone: a new one
        // takes its place.
        for _ in 0..2 {
            let jobs = self.jobs.get_or_insert_with(spawn);
            match jobs.send(job) {
                Ok(()) => break,
                Err(mpsc::SendError(back)) => {
                    job = back;
                    self.jobs = None;
                }
            }
        }
        Pending(answer)
    }
}

fn spawn() -> Sender<Job> {
    let (jobs, queue) = mpsc::channel::<Job>();
    std::thread::spawn(move || {
        for job in queue {
            // A panic is this picture's (its reply is dropped unanswered:
            // "the writing thread panicked"); the thread goes on with the
            // next, which must not be lost in a channel about to close.
            let kept = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                keep(&job.picture, &job.path, job.for_bless.as_deref())
            }));
            if let Ok(kept) = kept {
                let _ = job.reply.send(kept);
            }
        }
    });
    jobs
}

/// Bless's copy of a canonical picture is a link to the same file, not a
/// second encoding: bless checks the digest before it takes it.
fn keep(picture: &RgbaImage, path: &Path, for_bless: Option<&Path>) -> Kept {
    let digest = compare::picture_digest(picture);
    if let Some(dir) = path.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    let saved = compare::save_working_png(path, picture);
    let linked = for_bless.map(|bless| {
        if let Some(dir) = bless.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        match &saved {
            Ok(()) => compare::link_picture(path, bless),
            Err(_) => compare::save_working_png(bless, picture),
        }
    });
    Kept {
        digest,
        saved,
        linked,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vkgate-saver-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_picture_is_kept_with_its_digest_and_linked_for_bless() {
        let d = dir("keep");
        let picture = Arc::new(RgbaImage::from_pixel(4, 3, image::Rgba([9, 8, 7, 255])));
        let mut saver = Saver::default();
        let (path, bless) = (d.join("pictures/a.png"), d.join("actual/a.png"));
        let kept = saver
            .keep(Arc::clone(&picture), path.clone(), Some(bless.clone()))
            .wait()
            .expect("the writer answers");
        assert_eq!(kept.digest, compare::picture_digest(&picture));
        assert!(kept.saved.is_ok() && matches!(kept.linked, Some(Ok(()))));
        for p in [&path, &bless] {
            assert_eq!(compare::load_png(p).unwrap(), *picture);
        }
        // The same thread keeps the next one.
        let again = saver.keep(picture, d.join("pictures/b.png"), None).wait();
        assert!(again.is_some_and(|k| k.saved.is_ok() && k.linked.is_none()));
    }

    #[test]
    fn a_picture_that_cannot_be_written_says_why() {
        let d = dir("unwritable");
        std::fs::create_dir_all(&d).unwrap();
        // A file where the folder should be.
        std::fs::write(d.join("pictures"), b"not a folder").unwrap();
        let picture = Arc::new(RgbaImage::new(2, 2));
        let kept = Saver::default()
            .keep(picture, d.join("pictures/a.png"), None)
            .wait()
            .unwrap();
        assert!(kept.saved.is_err());
    }
}

//! Progress of a run: a bar on a terminal (indicatif), plain lines otherwise
//! (CI logs), where every case that did not pass is printed as it finishes.

use crate::outcome::Verdict;
use crate::results::schema::CaseResult;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    pub fn new(total: usize) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total as u64);
            if let Ok(style) =
                ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {wide_msg}")
            {
                bar.set_style(style);
            }
            bar
        });
        Progress { bar }
    }

    pub fn case(&mut self, r: &CaseResult, done: usize, total: usize) {
        let notable = !matches!(r.verdict, Verdict::Pass | Verdict::Skip);
        let line = format!("[{done}/{total}] {} {}: {}", r.verdict, r.name, r.message);
        match &self.bar {
            Some(bar) => {
                if notable {
                    bar.println(line);
                }
                bar.set_message(r.name.clone());
                bar.inc(1);
            }
            None => {
                if notable || done % 50 == 0 || done == total {
                    crate::errln!("{line}");
                }
            }
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

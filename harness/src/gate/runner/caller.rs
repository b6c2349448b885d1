//! One caller's side of running cases: its worker, the case it has sent
//! that worker ahead of the one running, and reruns.
//!
//! A worker is sent the next case while it runs the current one, so that it
//! goes from one case to the next without waiting for the parent: the
//! round trip (four thread wake-ups across two processes, about 0.2 ms a
//! case on a 2-vCPU VM) and the parent's own handling of each result
//! happen while the worker renders. What a worker was sent ahead is never
//! lost or misjudged: a worker that dies or hangs has run none of the cases
//! queued behind the one running, which are sent again to its successor,
//! and a rerun that must wait behind a case sent ahead reads that case's
//! answer first and keeps it for the case's turn.

use super::process::Answer;
use super::{Runner, Slot};
use crate::gate::judge::{judge, Attempt, Attempts, Findings};
use crate::gate::suite::Case;
use std::sync::atomic::Ordering;
use std::time::Instant;
use vkgate_schema::CaseResult;
use vkgate_schema::Outcome;

/// A caller's worker between cases, and what it was sent ahead.
#[derive(Default)]
pub struct Caller {
    pub(super) slot: Option<Slot>,
    /// The first attempt of a case sent ahead, read before its turn (a
    /// rerun of the case before it had to wait behind it).
    early: Option<Attempt>,
}

impl Caller {
    /// Whether `case`'s first attempt is already with this caller's worker
    /// or answered: a stopped run still finishes it, as a case in flight.
    pub fn holds(&self, case: &Case) -> bool {
        self.early.as_ref().is_some_and(|r| r.name() == case.name) || self.sent(case, 0)
    }

    fn sent(&self, case: &Case, attempt: u32) -> bool {
        match &self.slot {
            Some(Slot::Process(w)) => w.has_sent(&case.name, attempt),
            _ => false,
        }
    }

    fn take_early(&mut self, case: &Case) -> Option<Attempt> {
        self.early.take_if(|r| r.name() == case.name)
    }
}

impl Runner {
    /// Runs one case: the first attempt, then reruns of a failure its
    /// expectation does not explain. Returns the case judged on its own
    /// (the checks that need every case come later, `Runner::run_all`)
    /// and its attempts, to be judged again with what those checks find.
    /// `caller` holds this caller's worker between cases; a worker that
    /// crashed or hung is replaced. `next`, the case this caller runs
    /// next, is sent to the worker with this one's first attempt (see the
    /// module's comment).
    pub fn run_case(
        &self,
        case: &Case,
        caller: &mut Caller,
        next: Option<&Case>,
    ) -> (CaseResult, Attempts) {
        let expected = self.expectations.of(&case.name);
        if let Some(why) = self.skip_reason(case) {
            let mut a = Attempts::one(Attempt::ended(&case.name, Outcome::Skip, why));
            a.key = Some(case.key());
            return (judge(&a, &Findings::default(), &expected), a);
        }
        let first = match caller.take_early(case) {
            Some(r) => r,
            None => self.attempt(case, 0, caller, next),
        };
        // The case's time is its attempts', not that of a case sent ahead
        // that a rerun waited for.
        let mut took_ms = first.data().duration_ms;
        let mut reruns = vec![];
        let explained = expected.failure == Some(first.outcome());
        let stopped = || self.interrupted.load(Ordering::SeqCst);
        if first.outcome().is_failure() && !explained {
            for n in 1..=self.opts.reruns {
                if stopped() {
                    break; // a stopped run reruns nothing
                }
                self.read_ahead(caller);
                if stopped() {
                    break; // nor after waiting for the case sent ahead
                }
                let again = self.attempt(case, n, caller, None);
                took_ms += again.data().duration_ms;
                reruns.push(again.outcome());
                if again.outcome() == Outcome::Pass {
                    break;
                }
            }
        }
        let attempts = Attempts {
            first,
            reruns,
            duration_ms: took_ms,
            key: Some(case.key()),
        };
        (judge(&attempts, &Findings::default(), &expected), attempts)
    }

    /// One attempt of `case`, with `next` sent behind it. Its duration is
    /// the longer of the parent's wait (which includes starting a worker)
    /// and the worker's own measure (which includes the moments a case sent
    /// ahead ran before the parent began to wait for it).
    fn attempt(
        &self,
        case: &Case,
        attempt: u32,
        caller: &mut Caller,
        next: Option<&Case>,
    ) -> Attempt {
        let sent = caller.sent(case, attempt);
        if !sent {
            self.read_ahead(caller);
        }
        let start = Instant::now();
        if caller.slot.is_none() {
            match self.start_slot() {
                Ok(s) => caller.slot = Some(s),
                Err(why) => {
                    let mut r =
                        Attempt::ended(&case.name, Outcome::Crash, format!("no worker: {why}"));
                    r.data_mut().duration_ms = ms(start);
                    return r;
                }
            }
        }
        let answer = match &mut caller.slot {
            None => unreachable!("the slot was just filled"),
            Some(Slot::InProcess(exec)) => {
                let mut r = exec.run(&self.suite, case, attempt).0;
                let d = &mut r.data_mut().duration_ms;
                *d = d.max(ms(start));
                return r;
            }
            Some(Slot::Process(w)) => {
                if !sent {
                    w.send(&case.name, attempt);
                }
                if let Some(next) = next.filter(|n| n.name != case.name) {
                    w.send(&next.name, 0);
                }
                w.answer(self.kill_after(case))
            }
        };
        self.attempt_of(case, answer, caller, start)
    }

    /// Reads the answer of the case sent ahead, if any, and keeps it for
    /// that case's turn: the worker runs it before anything sent later.
    fn read_ahead(&self, caller: &mut Caller) {
        let Some(Slot::Process(w)) = &caller.slot else {
            return;
        };
        let Some(case) = w.sent().next().and_then(|(name, _)| self.suite.case(name)) else {
            return;
        };
        let start = Instant::now();
        let answer = match &mut caller.slot {
            Some(Slot::Process(w)) => w.answer(self.kill_after(case)),
            _ => unreachable!("checked above"),
        };
        let r = self.attempt_of(case, answer, caller, start);
        debug_assert!(caller.early.is_none(), "one case is sent ahead at most");
        caller.early = Some(r);
    }

    /// A worker's answer as an attempt of the case. A worker that died,
    /// hung or is leaving is let go, with whatever was sent to it behind
    /// this case (it never ran).
    fn attempt_of(
        &self,
        case: &Case,
        answer: Answer,
        caller: &mut Caller,
        start: Instant,
    ) -> Attempt {
        let mut r = match answer {
            Answer::Done(r, exits) => {
                // A crash of the gate itself (`RenderError::Internal`) keeps
                // the worker running; it is replaced all the same.
                if exits || matches!(r.outcome(), Outcome::Crash | Outcome::Timeout) {
                    caller.slot = None;
                }
                *r
            }
            Answer::Died(how) => {
                caller.slot = None;
                Attempt::ended(&case.name, Outcome::Crash, how)
            }
            Answer::TimedOut => {
                caller.slot = None;
                Attempt::ended(
                    &case.name,
                    Outcome::Timeout,
                    format!(
                        "no result within {:?}; the worker was killed",
                        self.kill_after(case)
                    ),
                )
            }
        };
        let d = &mut r.data_mut().duration_ms;
        *d = d.max(ms(start));
        r
    }
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

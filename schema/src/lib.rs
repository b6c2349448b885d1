//! vkgate's records, for everything that reads a run folder: vkgate itself
//! (report, merge, bless), its tests, and a CI script or dashboard, as
//! `nextest-metadata` serves nextest.
//!
//! - [`records`]: `results.json` (a [`Results`]: the [`RunHeader`] and one
//!   [`CaseResult`] per case, keyed by a [`CaseKey`]);
//! - [`journal`]: the lines of `results.jsonl`;
//! - [`outcome`]: what a case did ([`Outcome`]) and what that means against
//!   the device's expectations ([`Verdict`]);
//! - [`exit`]: the statuses `vkgate` and its workers exit with.
//!
//! It depends on neither ash nor the renderer. Read a run with
//! `serde_json::from_slice::<vkgate_schema::Results>(&bytes)`.

pub mod exit;
pub mod journal;
pub mod outcome;
pub mod records;

pub use journal::{JournalLine, JournalLineRef};
pub use outcome::{Outcome, Verdict};
pub use records::*;

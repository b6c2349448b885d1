//! The line protocol between `vkgate run` and its worker processes: JSON, one
//! message a line, each worker line prefixed so that anything else a driver
//! or layer prints to stdout is ignored rather than misread.

use crate::gate::judge::Attempt;
use serde::{Deserialize, Serialize};

pub const PREFIX: &str = "@@vkgate ";

/// Parent → worker.
#[derive(Debug, Serialize, Deserialize)]
pub struct Request {
    pub case: String,
    /// 0 for the first run, 1.. for reruns.
    pub attempt: u32,
}

/// Worker → parent.
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reply {
    /// The worker created its device and is ready for cases.
    Ready {
        device: String,
        /// The device's index and UUID: a worker started before the parent
        /// chose the device is checked against its choice.
        index: usize,
        uuid: String,
        validation: Option<String>,
        sync_validation: bool,
    },
    /// One attempt's result; `exits`: the worker leaves after it (its
    /// device is lost or a frame wait timed out), so the parent sends the
    /// cases queued behind it to another.
    Result { result: Box<Attempt>, exits: bool },
    /// The worker cannot go on (no device, bad suite); the run stops.
    Fatal(String),
}

pub fn encode<T: Serialize>(msg: &T) -> String {
    // Serialising these plain types cannot fail; fall back to a Fatal line.
    serde_json::to_string(msg).unwrap_or_else(|e| format!("{{\"fatal\":\"encode: {e}\"}}"))
}

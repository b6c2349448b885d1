//! An error as one line: its message, then each cause it names that the
//! message does not already hold ("caused by: …"), so that "failed to write
//! X" always carries the OS's reason (ENOSPC, EROFS, EIO).

pub fn with_causes(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": caused by: ");
            message.push_str(&text);
        }
        source = cause.source();
    }
    message
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_the_os_error_once() {
        let e = crate::results::ResultsError::io(
            "append to",
            std::path::Path::new("/out/results.jsonl"),
            std::io::Error::from_raw_os_error(28),
        );
        let text = super::with_causes(&e);
        assert!(text.starts_with("failed to append to `/out/results.jsonl`: caused by: "));
        assert!(
            text.contains("No space left on device (os error 28)"),
            "{text}"
        );
        assert_eq!(text.matches("os error").count(), 1);
    }
}

//! Exit statuses of `vkgate`, defined in one place (README, "Outcomes, verdicts and exit status").

/// Every case passed or matched its expectation.
pub const SUCCESS: i32 = 0;
/// Something regressed: a changed outcome, an unexpected pass, a timing bound.
pub const REGRESSION: i32 = 1;
/// A usage or input error (bad manifest, bad mesh, unsupported configuration).
pub const USAGE: i32 = 2;

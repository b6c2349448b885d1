//! `vkgate list`: the cases a run with the same arguments would execute.

use super::SelectArgs;
use super::{check_selection, split_args, CliResult};
use crate::gate::inputs::Inputs;
use crate::gate::suite::{Filter, Shard, Suite};
use vkgate_schema::exit;

pub(crate) fn list(a: &SelectArgs, inputs: &Inputs) -> CliResult {
    let (suite_path, filters) = split_args(&a.args);
    let suite = Suite::load_with(&suite_path, inputs.suite())?;
    let filter = Filter::new(&filters, &a.skip, a.exact)?;
    let shard = a.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    let cases = suite.select(&filter, shard);
    check_selection(cases.len(), &suite_path, &filters, shard, a.allow_empty)?;
    let target = a.profile.load()?;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for case in cases {
        // Under a profile, what the target itself cannot run is said on the
        // case's line (the host's limits are known only when it runs).
        let skip = target.as_ref().and_then(|t| {
            crate::gate::profile::intersect::target_skip(
                t,
                case.msaa,
                case.pass == vkgate_renderer::PassKind::Dynamic,
                (case.width, case.height),
            )
        });
        let line = match skip {
            Some(why) => format!("{}\tskip: {why}", case.name),
            None => case.name.clone(),
        };
        // A closed pipe (`vkgate list | head`) ends the listing quietly.
        if writeln!(out, "{line}").is_err() {
            break;
        }
    }
    Ok(exit::SUCCESS)
}

//! `vkgate devices`: the Vulkan devices found and what suites need of each.

use super::CliResult;
use super::ProfileArgs;
use clap::Args;
use vkgate_renderer::{DeviceChoice, Instance, Validation};
use vkgate_schema::exit;

/// The Vulkan devices found, with what the suite needs of each.
#[derive(Args, Debug, Clone)]
pub struct DevicesArgs {
    /// Print the devices as JSON (one object each), for scripts.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub profile: ProfileArgs,
}

pub(crate) fn devices(a: &DevicesArgs) -> CliResult {
    let json = a.json;
    let target = a.profile.load()?;
    let instance = Instance::new(Validation::Off)?;
    let list: Vec<_> = instance.devices().cloned().collect();
    if let Some(t) = &target {
        // What the profile removes from each device, what each lacks of
        // it, and what of the profile vkgate does not consult.
        for d in &list {
            crate::outln!(
                "{}",
                crate::gate::profile::intersect::describe(t, d).trim_end()
            );
        }
        return Ok(exit::SUCCESS);
    }
    if json {
        crate::outln!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(exit::SUCCESS);
    }
    if list.is_empty() {
        crate::outln!("no Vulkan devices found (install mesa-vulkan-drivers for lavapipe)");
    }
    let default = instance.choose(&DeviceChoice::Default).ok();
    for d in &list {
        let mark = if Some(d.index) == default {
            " (default)"
        } else {
            ""
        };
        crate::outln!("{}: {}{mark}", d.index, d.name);
        crate::outln!(
            "   driver       {} {} ({}; {})",
            d.driver,
            d.driver_version,
            d.driver_id,
            d.driver_info
        );
        crate::outln!(
            "   api          {}  type {}  uuid {}",
            d.api_version,
            d.device_type,
            d.uuid
        );
        crate::outln!("   msaa         {:?}", d.sample_counts);
        crate::outln!("   lazy memory  {}", yes(d.lazily_allocated_memory));
        crate::outln!(
            "   timestamps   {} (validBits {}, period {} ns)",
            yes(d.timestamp_valid_bits > 0),
            d.timestamp_valid_bits,
            d.timestamp_period_ns
        );
        crate::outln!(
            "   dynamic rendering {}  portability subset {}",
            yes(d.dynamic_rendering),
            yes(d.portability_subset)
        );
    }
    Ok(exit::SUCCESS)
}

pub(crate) fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

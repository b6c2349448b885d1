//! The run header: device, driver, validation, host and environment, so that
//! results from different machines and runs can be told apart and compared.

use super::Runner;
use crate::results::schema::{DeviceInfo, ExpectationsInfo, HostInfo, RunHeader, ValidationInfo};
use vkgate_renderer::Validation;

/// The commit vkgate was built from (or "unknown").
pub const COMMIT: &str = env!("VKGATE_COMMIT");

/// Environment variables that change which driver runs or how.
const RELEVANT_ENV: &[&str] = &[
    "VK_ICD_FILENAMES",
    "VK_DRIVER_FILES",
    "VK_INSTANCE_LAYERS",
    "VK_LAYER_PATH",
    "VK_LOADER_LAYERS_ENABLE",
    "LP_NUM_THREADS",
    "MESA_VK_DEVICE_SELECT",
    "MESA_LOADER_DRIVER_OVERRIDE",
    "MVK_CONFIG_USE_METAL_ARGUMENT_BUFFERS",
    "DISPLAY",
];

pub fn run_header(r: &Runner) -> RunHeader {
    let mut h = RunHeader::new();
    h.vkgate_commit = Some(COMMIT.to_string());
    h.suite = r.opts.suite.display().to_string();
    h.filters = r.opts.filters.clone();
    h.exact = r.opts.exact;
    h.shard = r.opts.shard.map(|s| (s.index, s.count));
    h.flaky_is_failure = r.opts.flaky_is_failure;
    h.injected = r.opts.inject.iter().map(ToString::to_string).collect();
    h.device = device_info(&r.device);
    h.validation = ValidationInfo {
        enabled: r.opts.validation != Validation::Off && r.validation_layer.is_some(),
        sync: r.opts.validation == Validation::OnWithSync && r.validation_layer.is_some(),
        layer_version: r.validation_layer.clone(),
    };
    h.host = host_info();
    h.environment = RELEVANT_ENV
        .iter()
        .filter_map(|k| std::env::var(k).ok().map(|v| (k.to_string(), v)))
        .collect();
    h.expectations = ExpectationsInfo {
        device_folder: Some(r.device.driver.clone()),
        found: r.expectations.is_present(),
    };
    h
}

pub fn device_info(d: &vkgate_renderer::DeviceInfo) -> DeviceInfo {
    DeviceInfo {
        name: d.name.clone(),
        uuid: d.uuid.clone(),
        driver: d.driver.clone(),
        driver_id: d.driver_id_code,
        driver_version: d.driver_version.clone(),
        api_version: d.api_version.clone(),
        vendor_id: d.vendor_id,
        device_id: d.device_id,
        device_type: d.device_type.clone(),
    }
}

pub fn host_info() -> HostInfo {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get() as u32);
    let os = std::fs::read_to_string("/etc/os-release")
        .ok()
        .and_then(|s| {
            s.lines().find_map(|l| {
                l.strip_prefix("PRETTY_NAME=")
                    .map(|v| v.trim_matches('"').to_string())
            })
        })
        .unwrap_or_else(|| std::env::consts::OS.to_string());
    let hostname = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    HostInfo {
        cpu,
        cores,
        os,
        hostname,
    }
}

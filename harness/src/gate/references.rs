//! Where a case's reference lies in a references folder: the run's worker,
//! its header, bless, envelope and calibrate all ask the same question.

use crate::gate::suite::{Case, FixtureSource, Suite};
use std::path::{Path, PathBuf};

/// The reference a case compares with. A fault fixture that draws a mesh
/// (`fault/wrong-image`, `fault/flaky`) compares with the reference of an
/// ordinary fixture that draws the same mesh, so that a wrong picture is
/// caught by a real comparison and a right one passes.
pub fn reference_path(suite: &Suite, case: &Case) -> PathBuf {
    if case.fixture.source.fault().is_some() {
        let mesh = case.fixture.source.mesh();
        if let Some(f) = suite
            .fixtures
            .iter()
            .find(|f| matches!(&f.source, FixtureSource::Mesh(p) if Some(p.as_path()) == mesh))
        {
            let own = case.reference_path();
            let fault_parts = case.fixture.name.split('/').count();
            let mut p = PathBuf::new();
            for seg in f.name.split('/') {
                p.push(seg);
            }
            for seg in own.iter().skip(fault_parts) {
                p.push(seg);
            }
            return p;
        }
    }
    case.reference_path()
}

/// Where a device family's override references live, relative to the
/// reference root.
pub fn override_dir(driver: &str) -> PathBuf {
    Path::new("overrides").join(driver)
}

//! `vkgate envelope --check`: every envelope in a references folder loaded
//! as a run loads it (digests, containment, width; see
//! `crate::gate::compare::envelope_checks`), with the widths measured against the
//! stated limits, so that a reviewer (and CI) sees the figures that justify
//! the constants, and any envelope that breaks them. Needs no device.

use crate::gate::compare::envelope::Envelope;
use crate::gate::compare::envelope_checks::{self, Widths};
use crate::gate::compare::load_png;
use crate::gate::error::GateError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One envelope's check.
#[derive(Debug)]
pub struct Audited {
    /// The picture the envelope bounds (`…/msaa-4.png`), relative to the
    /// references folder; a derived level has no file there.
    pub reference: PathBuf,
    pub derived: bool,
    /// What was measured (None for a refused envelope: its reason says
    /// what failed).
    pub widths: Option<Widths>,
    /// Why a run would refuse it; None when it loads.
    pub refused: Option<String>,
}

/// Every `*.envelope.json` under `references`, sorted.
fn sidecars(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let t = e.file_type()?;
        if t.is_dir() {
            sidecars(&e.path(), out)?;
        } else if t.is_file() && e.file_name().to_string_lossy().ends_with(".envelope.json") {
            out.push(e.path());
        }
    }
    Ok(())
}

/// Checks every envelope under `references`.
pub fn audit(references: &Path) -> Result<Vec<Audited>, GateError> {
    let mut found = vec![];
    sidecars(references, &mut found).map_err(|source| GateError::Io {
        path: references.to_owned(),
        source,
    })?;
    found.sort();
    let mut out = vec![];
    for sidecar in found {
        let name = sidecar.to_string_lossy();
        let reference = PathBuf::from(format!(
            "{}.png",
            &name[..name.len() - ".envelope.json".len()]
        ));
        let lo = load_png(&crate::gate::compare::envelope::lo_path(&reference));
        let (w, h) = lo.as_ref().map_or((0, 0), |l| l.dimensions());
        let picture = load_png(&reference).ok();
        let derived = picture.is_none();
        let loaded = match &picture {
            Some(p) => Envelope::load(&reference, p, w, h),
            None => Envelope::load_derived(&reference, w, h),
        };
        let (widths, refused) = match loaded {
            Ok(env) => (env.widths, None),
            Err(e) => (None, Some(e.to_string())),
        };
        out.push(Audited {
            reference: reference
                .strip_prefix(references)
                .unwrap_or(&reference)
                .to_owned(),
            derived,
            widths,
            refused,
        });
    }
    Ok(out)
}

/// The audit as a Markdown table, with the limits.
pub fn table(rows: &[Audited]) -> String {
    use envelope_checks::*;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Wide pixels reach more than {WIDTH_LEVELS} levels beyond the values within {HULL_RADIUS} pixels of the reference (blessed: at most {:.2} % of the pixels) or of the sources' bounds (derived: none); a derived level's silhouette covers at most {:.0} % of the picture.\n",
        WIDE_INTERIOR_SHARE * 100.0,
        MAX_SILHOUETTE_SHARE * 100.0
    );
    let _ = writeln!(
        s,
        "| envelope | kind | wide pixels | furthest | silhouette | verdict |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---|");
    for r in rows {
        let pct = |n: u64, of: u64| format!("{:.3} %", n as f64 * 100.0 / of.max(1) as f64);
        let (wide, furthest, sil) = match &r.widths {
            Some(w) => (
                pct(w.wide_interior + w.wide_silhouette, w.pixels),
                w.interior_excess.max(w.silhouette_excess).to_string(),
                if r.derived {
                    pct(w.silhouette_pixels, w.pixels)
                } else {
                    "-".into()
                },
            ),
            None => ("?".into(), "?".into(), "?".into()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {wide} | {furthest} | {sil} | {} |",
            r.reference.display(),
            if r.derived { "derived" } else { "blessed" },
            r.refused.as_deref().unwrap_or("ok")
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The limits hold for every committed envelope, loaded as a run loads
    /// it (digests, containment, width).
    #[test]
    fn every_committed_envelope_is_explained_by_its_reference() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference-images");
        let rows = audit(&root).unwrap();
        assert!(rows.len() >= 30, "{} envelopes", rows.len());
        let refused: Vec<_> = rows.iter().filter(|r| r.refused.is_some()).collect();
        assert!(refused.is_empty(), "{}", table(&rows));
        assert!(rows.iter().any(|r| r.derived) && rows.iter().any(|r| !r.derived));
    }

    /// A copy of the box's envelope with all-0/all-255 bounds and a
    /// sidecar rewritten to match them: refused by the width check.
    #[test]
    fn widened_bounds_with_a_matching_sidecar_are_refused() {
        let src =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference-images/box/front/256x256");
        let dir = std::env::temp_dir().join(format!("vkgate-audit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["msaa-1.png", "msaa-1.envelope.json"] {
            std::fs::copy(src.join(f), dir.join(f)).unwrap();
        }
        let reference = dir.join("msaa-1.png");
        let (lo, hi) = (
            image::RgbaImage::from_pixel(256, 256, image::Rgba([0; 4])),
            image::RgbaImage::from_pixel(256, 256, image::Rgba([255; 4])),
        );
        crate::gate::compare::save_png(&crate::gate::compare::envelope::lo_path(&reference), &lo)
            .unwrap();
        crate::gate::compare::save_png(&crate::gate::compare::envelope::hi_path(&reference), &hi)
            .unwrap();
        let sidecar = crate::gate::compare::envelope::sidecar_path(&reference);
        let mut meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
        meta["lo_digest"] = crate::gate::compare::picture_digest(&lo).into();
        meta["hi_digest"] = crate::gate::compare::picture_digest(&hi).into();
        std::fs::write(&sidecar, meta.to_string()).unwrap();
        let rows = audit(&dir).unwrap();
        let why = rows[0].refused.as_deref().unwrap();
        assert!(why.contains("width: 100.00 % of the pixels"), "{why}");
        // With the old sidecar kept, the digest names the changed file.
        std::fs::copy(src.join("msaa-1.envelope.json"), &sidecar).unwrap();
        let why = audit(&dir).unwrap().remove(0).refused.unwrap();
        assert!(
            why.starts_with("stale envelope") && why.contains("msaa-1.lo.png"),
            "{why}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// An edited silhouette of a derived level: stale without its sidecar,
    /// and with a rewritten sidecar still refused, since the background
    /// share says the pixels left out are partly covered.
    #[test]
    fn an_edited_silhouette_is_refused() {
        let src =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../reference-images/box/front/256x256");
        let dir = std::env::temp_dir().join(format!("vkgate-audit-sil-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in std::fs::read_dir(&src).unwrap() {
            let f = f.unwrap().file_name();
            let name = f.to_string_lossy();
            if name.starts_with("msaa-2.")
                || name.starts_with("msaa-1.")
                || name.starts_with("msaa-4.")
            {
                std::fs::copy(src.join(&f), dir.join(&f)).unwrap();
            }
        }
        let reference = dir.join("msaa-2.png");
        let path = crate::gate::compare::envelope::silhouette_path(&reference);
        let blank = image::RgbaImage::from_pixel(256, 256, image::Rgba([0, 0, 0, 255]));
        crate::gate::compare::save_png(&path, &blank).unwrap();
        let refused = |dir: &Path| {
            audit(dir)
                .unwrap()
                .into_iter()
                .find(|r| r.derived)
                .and_then(|r| r.refused)
                .unwrap()
        };
        let why = refused(&dir);
        assert!(
            why.starts_with("stale envelope") && why.contains("msaa-2.silhouette.png"),
            "{why}"
        );
        let sidecar = crate::gate::compare::envelope::sidecar_path(&reference);
        let mut meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
        meta["silhouette_digest"] = crate::gate::compare::picture_digest(&blank).into();
        std::fs::write(&sidecar, meta.to_string()).unwrap();
        let why = refused(&dir);
        assert!(why.contains("silhouette: 624 pixels that the background share says are partly covered are not on it"), "{why}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The parts of a result for the report's grouping, from its structured
//! axes: the case's key for suite cases, the point's key for accuracy
//! points. A result with neither (a run written before results carried
//! them, that is not a suite case) is its name as a whole: nothing is taken
//! apart here (schema-1 suite cases get their keys when they are loaded,
//! `CaseKey::from_legacy_name`).

/// The parts of a case name.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CaseName {
    /// Everything left of the view (may hold slashes).
    pub fixture: String,
    /// The component left of the resolution; empty when there is none.
    pub view: String,
    /// `WxH`, as written; empty when the name has none.
    pub res: String,
    pub threads: Option<u32>,
    pub msaa: Option<u32>,
    pub pass: Option<String>,
    /// Every `key-value` component right of the resolution other than
    /// threads, msaa and pass (e.g. `scale-0.5`, `filter-linear`), in order.
    pub other_knobs: Vec<(String, String)>,
}

impl CaseName {
    /// The parts of a result: from its [`CaseKey`] for a suite case, from
    /// its [`PointKey`] for an accuracy point, else its whole name as the
    /// fixture.
    ///
    /// [`CaseKey`]: vkgate_schema::CaseKey
    /// [`PointKey`]: vkgate_schema::PointKey
    pub fn of(c: &vkgate_schema::CaseResult) -> CaseName {
        match (&c.key, &c.point) {
            (Some(k), _) => CaseName {
                fixture: k.fixture.clone(),
                view: k.view.clone(),
                res: format!("{}x{}", k.size[0], k.size[1]),
                threads: Some(k.threads),
                msaa: Some(k.msaa),
                pass: Some(k.pass.clone()),
                other_knobs: vec![],
            },
            (None, Some(p)) => CaseName {
                fixture: p.fixture.clone(),
                view: p.view.clone(),
                res: format!("{}x{}", p.size[0], p.size[1]),
                threads: None,
                msaa: Some(p.msaa),
                pass: None,
                other_knobs: p.knobs.clone(),
            },
            (None, None) => CaseName {
                fixture: c.name.clone(),
                ..CaseName::default()
            },
        }
    }

    /// The name without its `threads-N` part: what Table 2 groups by.
    pub fn without_threads(&self) -> String {
        self.rebuild(true, false)
    }

    /// The name without its `pass-P` and `threads-N` parts: what the pass
    /// configuration table groups by.
    pub fn without_threads_and_pass(&self) -> String {
        self.rebuild(true, true)
    }

    fn rebuild(&self, drop_threads: bool, drop_pass: bool) -> String {
        let mut parts: Vec<String> = vec![self.fixture.clone()];
        if !self.res.is_empty() {
            parts.push(self.view.clone());
            parts.push(self.res.clone());
        }
        if let (false, Some(t)) = (drop_threads, self.threads) {
            parts.push(format!("threads-{t}"));
        }
        if let Some(m) = self.msaa {
            parts.push(format!("msaa-{m}"));
        }
        for (k, v) in &self.other_knobs {
            parts.push(if v.is_empty() {
                k.clone()
            } else {
                format!("{k}-{v}")
            });
        }
        if let (false, Some(p)) = (drop_pass, &self.pass) {
            parts.push(format!("pass-{p}"));
        }
        parts.join("/")
    }

    /// A short label of the knobs that change the picture's accuracy:
    /// `msaa-4 scale-0.5 filter-linear pass-tiled`.
    pub fn knob_label(&self) -> String {
        let mut parts = Vec::new();
        if let Some(m) = self.msaa {
            parts.push(format!("msaa-{m}"));
        }
        for (k, v) in &self.other_knobs {
            parts.push(if v.is_empty() {
                k.clone()
            } else {
                format!("{k}-{v}")
            });
        }
        if let Some(p) = &self.pass {
            parts.push(format!("pass-{p}"));
        }
        parts.join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vkgate_schema::{CaseKey, CaseResult, Outcome, PointKey, Verdict};

    fn result(name: &str) -> CaseResult {
        CaseResult::new(name, Outcome::Pass, Verdict::Pass)
    }

    #[test]
    fn a_suite_case_is_read_from_its_key() {
        let mut c = result("anything: the name is not read");
        c.key = Some(CaseKey::new("mask", "front", [256, 256], 4, 4, "tiled"));
        let n = CaseName::of(&c);
        assert_eq!(
            (n.fixture.as_str(), n.view.as_str(), n.res.as_str()),
            ("mask", "front", "256x256")
        );
        assert_eq!(
            (n.threads, n.msaa, n.pass.as_deref()),
            (Some(4), Some(4), Some("tiled"))
        );
        assert_eq!(n.without_threads(), "mask/front/256x256/msaa-4/pass-tiled");
        assert_eq!(n.without_threads_and_pass(), "mask/front/256x256/msaa-4");
        assert_eq!(n.knob_label(), "msaa-4 pass-tiled");
    }

    #[test]
    fn an_accuracy_point_is_read_from_its_point_key() {
        let mut c = result("fault/crash/side/64x64/msaa-1/scale-0.5");
        c.point = Some(PointKey {
            fixture: "fault/crash".into(),
            view: "side".into(),
            size: [64, 64],
            msaa: 1,
            knobs: vec![("scale".into(), "0.5".into())],
        });
        let n = CaseName::of(&c);
        assert_eq!(n.fixture, "fault/crash");
        assert_eq!(n.view, "side");
        assert_eq!(n.threads, None);
        assert_eq!(n.knob_label(), "msaa-1 scale-0.5");
    }

    #[test]
    fn a_result_with_neither_key_is_its_whole_name() {
        let n = CaseName::of(&result("a/b/c/threads-2"));
        assert_eq!(n.fixture, "a/b/c/threads-2");
        assert_eq!((n.threads, n.msaa, n.pass.as_deref()), (None, None, None));
        assert_eq!(n.without_threads(), "a/b/c/threads-2");
    }
}

//! The parts of a result's name for the report's grouping: from the case's
//! key for suite cases, and for other results (accuracy points) the name
//! taken apart: `fixture/view/WxH/threads-N/msaa-M/pass-P`, read
//! from the right so that a fixture holding a slash (`fault/crash`) stays
//! whole, and leniently: a name that does not follow the pattern still gives
//! a fixture (the whole name) and no knobs, never an error.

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

fn is_resolution(s: &str) -> bool {
    let Some((w, h)) = s.split_once('x') else {
        return false;
    };
    !w.is_empty()
        && !h.is_empty()
        && w.bytes().all(|b| b.is_ascii_digit())
        && h.bytes().all(|b| b.is_ascii_digit())
}

impl CaseName {
    /// The parts of a result's name: from its [`CaseKey`] for a suite case
    /// (nothing is parsed), else, for results that are not suite cases
    /// (accuracy points such as `mask/front/256x256/msaa-4/scale-0.5`), by
    /// taking the name apart leniently.
    ///
    /// [`CaseKey`]: vkgate_schema::CaseKey
    pub fn of(c: &vkgate_schema::CaseResult) -> CaseName {
        match &c.key {
            Some(k) => CaseName {
                fixture: k.fixture.clone(),
                view: k.view.clone(),
                res: format!("{}x{}", k.size[0], k.size[1]),
                threads: Some(k.threads),
                msaa: Some(k.msaa),
                pass: Some(k.pass.clone()),
                other_knobs: vec![],
            },
            None => CaseName::parse(&c.name),
        }
    }

    /// Parses a result name; never fails.
    pub fn parse(name: &str) -> CaseName {
        let parts: Vec<&str> = name.split('/').collect();
        let mut out = CaseName::default();
        // The resolution: the rightmost `WxH` component with a view and a
        // fixture left of it.
        let res_at = (2..parts.len()).rev().find(|&i| is_resolution(parts[i]));
        let Some(r) = res_at else {
            // No resolution: the knobs are the trailing `key-value` parts
            // that we know; the rest is the fixture.
            let mut end = parts.len();
            while end > 1 {
                let p = parts[end - 1];
                if p.starts_with("threads-") || p.starts_with("msaa-") || p.starts_with("pass-") {
                    end -= 1;
                } else {
                    break;
                }
            }
            out.fixture = parts[..end].join("/");
            out.take_knobs(&parts[end..]);
            return out;
        };
        out.res = parts[r].to_owned();
        out.view = parts[r - 1].to_owned();
        out.fixture = parts[..r - 1].join("/");
        out.take_knobs(&parts[r + 1..]);
        out
    }

    fn take_knobs(&mut self, parts: &[&str]) {
        for p in parts {
            if let Some(v) = p.strip_prefix("threads-") {
                match v.parse() {
                    Ok(n) => self.threads = Some(n),
                    Err(_) => self.other_knobs.push(("threads".into(), v.into())),
                }
            } else if let Some(v) = p.strip_prefix("msaa-") {
                match v.parse() {
                    Ok(n) => self.msaa = Some(n),
                    Err(_) => self.other_knobs.push(("msaa".into(), v.into())),
                }
            } else if let Some(v) = p.strip_prefix("pass-") {
                self.pass = Some(v.to_owned());
            } else if let Some((k, v)) = p.split_once('-') {
                self.other_knobs.push((k.to_owned(), v.to_owned()));
            } else {
                self.other_knobs.push(((*p).to_owned(), String::new()));
            }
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

    #[test]
    fn standard_name() {
        let n = CaseName::parse("mask/front/256x256/threads-4/msaa-4/pass-tiled");
        assert_eq!(n.fixture, "mask");
        assert_eq!(n.view, "front");
        assert_eq!(n.res, "256x256");
        assert_eq!(n.threads, Some(4));
        assert_eq!(n.msaa, Some(4));
        assert_eq!(n.pass.as_deref(), Some("tiled"));
        assert_eq!(n.without_threads(), "mask/front/256x256/msaa-4/pass-tiled");
        assert_eq!(n.without_threads_and_pass(), "mask/front/256x256/msaa-4");
        assert_eq!(n.knob_label(), "msaa-4 pass-tiled");
    }

    #[test]
    fn fixture_with_slash_and_extra_knobs() {
        let n = CaseName::parse("fault/crash/side/64x64/threads-1/msaa-1/scale-0.5/pass-load");
        assert_eq!(n.fixture, "fault/crash");
        assert_eq!(n.view, "side");
        assert_eq!(n.other_knobs, vec![("scale".to_owned(), "0.5".to_owned())]);
        assert_eq!(n.knob_label(), "msaa-1 scale-0.5 pass-load");
    }

    #[test]
    fn odd_names_do_not_panic() {
        for s in [
            "",
            "/",
            "x",
            "a/b",
            "a/1x1",
            "threads-x/msaa-",
            "a/b/c/threads-2",
        ] {
            let n = CaseName::parse(s);
            let _ = (n.without_threads(), n.knob_label());
        }
        let n = CaseName::parse("a/b/c/threads-2");
        assert_eq!(n.fixture, "a/b/c");
        assert_eq!(n.threads, Some(2));
    }
}

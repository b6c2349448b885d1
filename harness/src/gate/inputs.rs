//! What a command may read, as the command line set it: the loaders' limits
//! and confinement, the case cap and the mesh cache's folder. One value,
//! built once in `cli::main_with` and handed down to every suite load,
//! scene load and worker: no setting of the process, so two runs in one
//! process (tests do this) can differ, and a worker gets exactly its
//! parent's through [`Inputs::worker_args`].

use super::mesh_cache;
use super::suite::{self, MAX_CASES};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use vkgate_renderer::scene::confine::Confinement;
use vkgate_renderer::scene::{LoadOptions, Scene, SceneError};

#[derive(Clone, Debug, PartialEq)]
pub struct Inputs {
    /// The mesh size limit, texture limits and confinement of every load.
    pub scene: LoadOptions,
    /// The most cases a manifest may expand to (`--max-cases`).
    pub max_cases: usize,
    /// The mesh cache's folder; `None`: no cache (`--no-cache`).
    pub mesh_cache: Option<PathBuf>,
}

/// The defaults with no cache: what a test or a library caller that names
/// nothing gets.
impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            scene: LoadOptions::default(),
            max_cases: MAX_CASES,
            mesh_cache: None,
        }
    }
}

impl Inputs {
    /// How suites load under these inputs: meshes checked, the case cap.
    pub fn suite(&self) -> suite::LoadOptions {
        suite::LoadOptions {
            check_meshes: true,
            max_cases: self.max_cases,
        }
    }

    /// Loads a mesh under these inputs, through the cache if there is one.
    pub fn load_scene(&self, path: &Path) -> Result<(Scene, mesh_cache::Outcome), SceneError> {
        mesh_cache::load(path, &self.scene, self.mesh_cache.as_deref())
    }

    /// The global flags that give a worker process these same inputs.
    pub fn worker_args(&self) -> Vec<OsString> {
        let mut args: Vec<OsString> = vec![];
        if self.scene.confinement == Confinement::Anywhere {
            args.push("--allow-outside-paths".into());
        }
        if self.max_cases != MAX_CASES {
            args.extend(["--max-cases".into(), self.max_cases.to_string().into()]);
        }
        if let Some(max) = self.scene.max_mesh_bytes {
            args.extend(["--max-mesh-bytes".into(), max.to_string().into()]);
        }
        match &self.mesh_cache {
            Some(dir) => args.extend(["--cache".into(), dir.into()]),
            None => args.push("--no-cache".into()),
        }
        args
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser as _;

    /// What a worker is given parses back, through the real command line,
    /// into the inputs its parent had.
    #[test]
    fn worker_args_give_the_worker_its_parents_inputs() {
        let parents = [
            Inputs::default(),
            Inputs {
                scene: LoadOptions {
                    max_mesh_bytes: Some(1234),
                    confinement: Confinement::Anywhere,
                    ..LoadOptions::default()
                },
                max_cases: 77,
                mesh_cache: Some(PathBuf::from("/tmp/a cache")),
            },
        ];
        for parent in parents {
            let mut argv: Vec<OsString> = vec!["vkgate".into()];
            argv.extend(parent.worker_args());
            argv.push("list".into());
            let cli = crate::cli::Cli::try_parse_from(argv).unwrap();
            assert_eq!(cli.inputs(), parent);
        }
    }
}

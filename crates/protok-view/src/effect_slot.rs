//! The effect being edited: loaded from a built-in name or a file, watched for changes and
//! reloaded, keeping the last good version running when an edit breaks it.
use protok_fx::format::{FileIncludes, IncludeSource};
use protok_fx::{Capabilities, Effect, EffectRunner, Params, Registry};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often watched files are looked at.
pub const POLL_INTERVAL: Duration = Duration::from_millis(200);

/// An include source that remembers the files it read (they are watched too).
struct Recording {
    read: RefCell<Vec<PathBuf>>,
}

impl IncludeSource for Recording {
    fn load(&self, from: &Path, name: &str) -> protok_fx::Result<(PathBuf, String)> {
        let r = FileIncludes.load(from, name);
        if let Ok((p, _)) = &r {
            self.read.borrow_mut().push(p.clone());
        }
        r
    }
}

/// What identifies a version of a file on disk.
#[derive(Clone, Debug, PartialEq)]
struct Stamp {
    modified: Option<SystemTime>,
    len: u64,
    /// The text itself: editors that save twice within the clock's resolution, or keep
    /// the size, still count as a change.
    text: Vec<u8>,
}

fn stamp(p: &Path) -> Option<Stamp> {
    let m = std::fs::metadata(p).ok()?;
    Some(Stamp {
        modified: m.modified().ok(),
        len: m.len(),
        text: if m.len() <= protok_fx::MAX_EFFECT_FILE_BYTES {
            std::fs::read(p).ok()?
        } else {
            Vec::new()
        },
    })
}

/// What a reload did.
#[derive(Clone, Debug, PartialEq)]
pub enum Reload {
    /// The new version runs.
    Loaded,
    /// The new version has an error (shown; the last good version keeps running).
    Failed(String),
}

/// The effect: its source, the runner of its last good version, the last load error.
pub struct EffectSlot {
    /// The name it was opened by (a built-in name or a path).
    pub name: String,
    /// The file, when it came from one (then it is watched).
    pub file: Option<PathBuf>,
    /// The running version.
    pub runner: EffectRunner,
    /// The last load's error (file:line:col: message), while the file stays broken.
    pub error: Option<String>,
    /// Successful reloads.
    pub reloads: u32,
    /// Failed reloads.
    pub failures: u32,
    watched: Vec<(PathBuf, Option<Stamp>)>,
    last_poll: Instant,
}

/// Loads an effect by name: a file when the name ends in `.toml` or names a file, else
/// a built-in one. Returns the effect and the files it was read from.
fn load(name: &str, registry: &Registry) -> Result<(Effect, Vec<PathBuf>), String> {
    let path = Path::new(name);
    if name.ends_with(".toml") || path.is_file() {
        let rec = Recording {
            read: RefCell::new(Vec::new()),
        };
        let r = protok_fx::load_effect_with(path, registry, &rec).map_err(|e| e.to_string());
        let mut files = vec![path.to_path_buf()];
        files.extend(rec.read.into_inner());
        r.map(|e| (e, files))
    } else {
        protok_fx::builtin_effect_with(name, registry)
            .map(|e| (e, Vec::new()))
            .map_err(|e| e.to_string())
    }
}

/// Copies into `new` the values of `old` that were changed from their defaults, where
/// `new` has a parameter of the same name and type. A default edited in the file shows;
/// a value set in the panel stays.
pub fn carry_over(old: &Params, new: &mut Params) {
    for d in old.decls() {
        let Some(v) = old.get(&d.name) else {
            continue;
        };
        let same = new.decls().iter().any(|n| n.name == d.name && n.ty == d.ty);
        if same && *v != d.default {
            let _ = new.set(&d.name, v.clone());
        }
    }
}

impl EffectSlot {
    /// Opens an effect, chooses the technique and applies `name=value` assignments.
    pub fn open(
        name: &str,
        technique: Option<&str>,
        sets: &[String],
        registry: &Registry,
    ) -> Result<EffectSlot, String> {
        let (effect, files) = load(name, registry)?;
        let mut runner = EffectRunner::new(effect, technique, &Capabilities::protok())
            .map_err(|e| e.to_string())?;
        runner
            .params_mut()
            .apply_assignments(sets)
            .map_err(|e| e.to_string())?;
        let file = (!files.is_empty()).then(|| PathBuf::from(name));
        Ok(EffectSlot {
            name: name.to_string(),
            file,
            runner,
            error: None,
            reloads: 0,
            failures: 0,
            watched: files.iter().map(|p| (p.clone(), stamp(p))).collect(),
            last_poll: Instant::now(),
        })
    }

    /// Reload attempts so far (successful and failed).
    pub fn attempts(&self) -> u32 {
        self.reloads + self.failures
    }

    /// Switches technique, keeping the parameter values.
    pub fn set_technique(&mut self, name: &str) -> Result<(), String> {
        let effect = self.runner.effect().clone();
        let mut runner = EffectRunner::new(effect, Some(name), &Capabilities::protok())
            .map_err(|e| e.to_string())?;
        if runner.technique().name != name {
            return Err(format!(
                "effect `{}` has no technique `{name}` this pipeline runs",
                self.runner.effect().name
            ));
        }
        carry_over(self.runner.params(), runner.params_mut());
        runner.time = self.runner.time;
        self.runner = runner;
        Ok(())
    }

    /// Looks at the watched files (at most every [`POLL_INTERVAL`]) and reloads when one
    /// changed. `None` when nothing changed.
    pub fn poll(&mut self, registry: &Registry) -> Option<Reload> {
        if self.file.is_none() || self.last_poll.elapsed() < POLL_INTERVAL {
            return None;
        }
        self.last_poll = Instant::now();
        let changed = self.watched.iter().any(|(p, s)| stamp(p) != *s);
        changed.then(|| self.reload(registry))
    }

    /// Reloads now: on success the new version runs with the current technique (or the
    /// first that runs, if the edit removed it) and the parameter values that still fit;
    /// on failure the error is kept for display and the last good version keeps running.
    pub fn reload(&mut self, registry: &Registry) -> Reload {
        let Some(file) = self.file.clone() else {
            return Reload::Loaded;
        };
        let name = file.to_string_lossy().into_owned();
        let result = load(&name, registry).and_then(|(effect, files)| {
            let tech = self.runner.technique().name.clone();
            let caps = Capabilities::protok();
            let keep = effect.techniques.iter().any(|t| t.name == tech);
            let runner = EffectRunner::new(effect, keep.then_some(tech.as_str()), &caps)
                .map_err(|e| e.to_string())?;
            Ok((runner, files))
        });
        match result {
            Ok((mut runner, files)) => {
                carry_over(self.runner.params(), runner.params_mut());
                runner.time = self.runner.time;
                self.runner = runner;
                self.watched = files.iter().map(|p| (p.clone(), stamp(p))).collect();
                self.error = None;
                self.reloads += 1;
                Reload::Loaded
            }
            Err(e) => {
                // Watch what was read last time plus the main file's new state, so that
                // the next save (which fixes it) is seen.
                for (p, s) in &mut self.watched {
                    *s = stamp(p);
                }
                self.error = Some(e.clone());
                self.failures += 1;
                Reload::Failed(e)
            }
        }
    }
}

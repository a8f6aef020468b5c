//! `protok view --script FILE`: a list of commands run against the viewer between frames,
//! so tests (and demos) drive the same window a person does.
//!
//! One command a line, `#` starts a comment:
//!
//! ```text
//! set NAME VALUE          # an effect parameter (the syntax of --set)
//! technique NAME          # switch technique
//! view NAME               # final, depth, normals, albedo, overdraw, mip_level,
//!                         # quad_utilisation, wireframe, target:NAME, frame_depth
//! scene NAME              # a built-in scene, a preview mesh (sphere, teapot, ...) or a file
//! effect NAME             # a built-in effect or an effect file
//! camera orbit|fly        # camera mode
//! orbit DX DY             # turn the camera as a mouse drag of DX, DY pixels would
//! zoom STEPS              # wheel steps (positive = closer)
//! scale F                 # render scale (0.25..1); `scale auto` / `scale fixed`
//! wait N                  # let N frames pass
//! wait_reload SECONDS     # until the effect file was reloaded (or failed to), at most SECONDS
//! screenshot PATH         # the window as PNG, after the commands before it took effect
//! save_preset PATH        # the effect's parameter values as JSON
//! load_preset PATH
//! quit
//! ```
use crate::camera::CameraMode;
use std::path::{Path, PathBuf};

/// One script command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Sets an effect parameter from text.
    Set(String, String),
    /// Switches technique.
    Technique(String),
    /// Switches the view.
    View(String),
    /// Opens a scene.
    Scene(String),
    /// Opens an effect.
    Effect(String),
    /// Camera mode.
    Camera(CameraMode),
    /// A drag of the camera by (dx, dy) pixels.
    Orbit(f32, f32),
    /// Wheel steps.
    Zoom(f32),
    /// Render scale.
    Scale(f32),
    /// Automatic render scale on or off.
    AutoScale(bool),
    /// Lets frames pass.
    Wait(u32),
    /// Waits for a reload attempt, at most this many seconds.
    WaitReload(f32),
    /// Saves the window.
    Screenshot(PathBuf),
    /// Saves a preset.
    SavePreset(PathBuf),
    /// Loads a preset.
    LoadPreset(PathBuf),
    /// Ends the viewer.
    Quit,
}

impl Command {
    /// Whether the command changes what the next frame shows (a screenshot after it waits
    /// for one frame).
    pub fn changes_state(&self) -> bool {
        !matches!(
            self,
            Command::Wait(_)
                | Command::WaitReload(_)
                | Command::Screenshot(_)
                | Command::SavePreset(_)
                | Command::Quit
        )
    }
}

/// A parsed script: its commands with their line numbers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Script {
    /// Where it came from (for messages).
    pub file: PathBuf,
    /// `(line, command)` in order.
    pub commands: Vec<(usize, Command)>,
}

fn number(file: &Path, line: usize, s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("{}:{line}: `{s}` is not a number", file.display()))
}

impl Script {
    /// Reads and parses a script file.
    pub fn load(path: &Path) -> Result<Script, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Script::parse(&text, path)
    }

    /// Parses a script's text; `file` names it in errors (`file:line: message`).
    ///
    /// ```
    /// use protok_view::script::{Command, Script};
    /// let s = Script::parse("set shininess 64\nscreenshot a.png # after it\n", "s.txt".as_ref()).unwrap();
    /// assert_eq!(s.commands[0].1, Command::Set("shininess".into(), "64".into()));
    /// assert!(Script::parse("jump 3", "s.txt".as_ref()).unwrap_err().starts_with("s.txt:1:"));
    /// ```
    pub fn parse(text: &str, file: &Path) -> Result<Script, String> {
        let mut commands = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let body = raw.split('#').next().unwrap_or("").trim();
            if body.is_empty() {
                continue;
            }
            let (word, rest) = body.split_once(char::is_whitespace).unwrap_or((body, ""));
            let rest = rest.trim();
            let err = |m: &str| format!("{}:{line}: {m}", file.display());
            let need = |what: &str| -> Result<String, String> {
                if rest.is_empty() {
                    Err(err(&format!("`{word}` needs {what}")))
                } else {
                    Ok(rest.to_string())
                }
            };
            let c = match word {
                "set" => {
                    let r = need("a parameter name and a value")?;
                    let (n, v) = r
                        .split_once(char::is_whitespace)
                        .ok_or_else(|| err("`set` needs a parameter name and a value"))?;
                    Command::Set(n.to_string(), v.trim().to_string())
                }
                "technique" => Command::Technique(need("a technique name")?),
                "view" => Command::View(need("a view name")?),
                "scene" => Command::Scene(need("a scene name or file")?),
                "effect" => Command::Effect(need("an effect name or file")?),
                "camera" => match rest {
                    "orbit" => Command::Camera(CameraMode::Orbit),
                    "fly" => Command::Camera(CameraMode::Fly),
                    _ => return Err(err("`camera` takes orbit or fly")),
                },
                "orbit" => {
                    let v: Vec<&str> = rest.split_whitespace().collect();
                    if v.len() != 2 {
                        return Err(err("`orbit` takes DX DY"));
                    }
                    Command::Orbit(number(file, line, v[0])?, number(file, line, v[1])?)
                }
                "zoom" => Command::Zoom(number(file, line, &need("a number of steps")?)?),
                "scale" => match rest {
                    "auto" => Command::AutoScale(true),
                    "fixed" => Command::AutoScale(false),
                    s => {
                        let f = number(file, line, s)?;
                        if !(0.1..=1.0).contains(&f) {
                            return Err(err("`scale` takes a factor in 0.1..=1, auto or fixed"));
                        }
                        Command::Scale(f)
                    }
                },
                "wait" => Command::Wait(
                    rest.parse()
                        .map_err(|_| err("`wait` takes a number of frames"))?,
                ),
                "wait_reload" => {
                    let s = if rest.is_empty() { 10.0 } else { number(file, line, rest)? };
                    Command::WaitReload(s)
                }
                "screenshot" => Command::Screenshot(need("a file name")?.into()),
                "save_preset" => Command::SavePreset(need("a file name")?.into()),
                "load_preset" => Command::LoadPreset(need("a file name")?.into()),
                "quit" => Command::Quit,
                other => {
                    return Err(err(&format!(
                        "unknown command `{other}`; expected set, technique, view, scene, effect, camera, orbit, zoom, scale, wait, wait_reload, screenshot, save_preset, load_preset or quit"
                    )))
                }
            };
            commands.push((line, c));
        }
        Ok(Script {
            file: file.to_path_buf(),
            commands,
        })
    }
}

/// What the front end does after a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Render another frame.
    Continue,
    /// The script is done (or said `quit`).
    Quit,
}

/// Runs a script against a viewer, a few commands after each frame.
///
/// Commands that change state run at once, one after the other; a `screenshot` after any
/// of them waits for the next frame, so the picture shows them. `wait N` lets N frames
/// pass; `wait_reload S` lets frames pass until the effect file was reloaded (or failed to
/// load) since the command was reached, and fails after S seconds.
pub struct Runner {
    script: Script,
    next: usize,
    dirty: bool,
    frames_left: u32,
    reload: Option<(std::time::Instant, u32, f32, usize)>,
}

impl Runner {
    /// A runner at the script's first command.
    pub fn new(script: Script) -> Runner {
        Runner {
            script,
            next: 0,
            dirty: true,
            frames_left: 0,
            reload: None,
        }
    }

    /// Call after each rendered frame.
    pub fn after_frame(&mut self, v: &mut crate::Viewer) -> Result<Step, String> {
        self.dirty = false;
        if self.frames_left > 0 {
            self.frames_left -= 1;
            if self.frames_left > 0 {
                return Ok(Step::Continue);
            }
        }
        if let Some((since, attempts, secs, line)) = self.reload {
            if v.effect.attempts() > attempts {
                self.reload = None;
            } else if since.elapsed().as_secs_f32() > secs {
                return Err(format!(
                    "{}:{line}: the effect was not reloaded within {secs} s",
                    self.script.file.display()
                ));
            } else {
                std::thread::sleep(std::time::Duration::from_millis(10));
                return Ok(Step::Continue);
            }
        }
        loop {
            let Some((line, c)) = self.script.commands.get(self.next).cloned() else {
                return Ok(Step::Quit);
            };
            let at = |e: String| format!("{}:{line}: {e}", self.script.file.display());
            match c {
                Command::Screenshot(_) if self.dirty => return Ok(Step::Continue),
                Command::Quit => return Ok(Step::Quit),
                Command::Wait(n) => {
                    self.next += 1;
                    if n > 0 {
                        self.frames_left = n;
                        return Ok(Step::Continue);
                    }
                }
                Command::WaitReload(secs) => {
                    self.next += 1;
                    if v.effect.file.is_none() {
                        return Err(at("`wait_reload`: the effect is not from a file".into()));
                    }
                    self.reload =
                        Some((std::time::Instant::now(), v.effect.attempts(), secs, line));
                    return Ok(Step::Continue);
                }
                c => {
                    v.apply(&c).map_err(at)?;
                    self.next += 1;
                    self.dirty |= c.changes_state();
                }
            }
        }
    }
}

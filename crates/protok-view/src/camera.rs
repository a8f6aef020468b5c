//! The viewer's cameras: an orbit camera (turn about a target, zoom, pan) and a fly camera
//! (look around, move with the keyboard), both made into a protok-scene [`Camera`].
use glam::{Mat4, Vec3};
use protok_scene::scene::{Camera, Projection, Scene};

/// How mouse and keyboard move the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraMode {
    /// Left drag turns about the target, right (or middle) drag pans, the wheel zooms.
    Orbit,
    /// Drag looks around; W/A/S/D move, Q/E go down/up, Shift is faster.
    Fly,
}

/// The state of both cameras (they share position and direction, so switching keeps the view).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraRig {
    /// The active mode.
    pub mode: CameraMode,
    /// The point the orbit camera turns about.
    pub target: Vec3,
    /// Distance from the target.
    pub distance: f32,
    /// Turn about +Y (radians); 0 looks down -Z.
    pub yaw: f32,
    /// Elevation (radians), within ±89°.
    pub pitch: f32,
    /// Vertical field of view (radians).
    pub yfov: f32,
    /// The scene's size, which sets the near and far planes and the speed of movement.
    pub scale: f32,
}

const PITCH_LIMIT: f32 = 89.0 * std::f32::consts::PI / 180.0;

impl CameraRig {
    /// A rig that starts where the scene's default camera is, turning about the centre of
    /// the scene's bounds.
    pub fn for_scene(scene: &Scene) -> CameraRig {
        let (lo, hi) = scene
            .bounds()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let centre = (lo + hi) * 0.5;
        let scale = ((hi - lo).length() * 0.5).max(1e-3);
        let cam = scene.default_camera();
        let eye = cam.eye();
        let forward = -cam.world.z_axis.truncate().normalize_or(Vec3::NEG_Z);
        // The target: the point of the view axis closest to the scene's centre.
        let t = (centre - eye).dot(forward).max(scale * 0.1);
        let target = eye + forward * t;
        let yfov = match cam.projection {
            Projection::Perspective { yfov, .. } => yfov,
            Projection::Orthographic { .. } => 0.8,
        };
        let mut rig = CameraRig {
            mode: CameraMode::Orbit,
            target,
            distance: t,
            yaw: 0.0,
            pitch: 0.0,
            yfov,
            scale,
        };
        rig.look_along(forward);
        rig
    }

    fn look_along(&mut self, forward: Vec3) {
        let f = forward.normalize_or(Vec3::NEG_Z);
        self.pitch = f.y.clamp(-1.0, 1.0).asin().clamp(-PITCH_LIMIT, PITCH_LIMIT);
        self.yaw = (-f.x).atan2(-f.z);
    }

    /// The unit vector the camera looks along.
    pub fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sy * cp, sp, -cy * cp)
    }

    /// Camera right and up (world space).
    fn basis(&self) -> (Vec3, Vec3) {
        let f = self.forward();
        let right = f.cross(Vec3::Y).normalize_or(Vec3::X);
        (right, right.cross(f))
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        self.target - self.forward() * self.distance
    }

    /// Turns by a mouse drag of `dx, dy` pixels: about the target (orbit) or in place (fly).
    pub fn drag_turn(&mut self, dx: f32, dy: f32) {
        let eye = self.eye();
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch - dy * 0.008).clamp(-PITCH_LIMIT, PITCH_LIMIT);
        if self.mode == CameraMode::Fly {
            // Fly: the eye stays, the target moves.
            self.target = eye + self.forward() * self.distance;
        }
    }

    /// Pans by a drag of `dx, dy` pixels in a view `height` pixels tall (the target moves
    /// with the cursor at its distance).
    pub fn drag_pan(&mut self, dx: f32, dy: f32, height: f32) {
        let (right, up) = self.basis();
        let per_pixel = 2.0 * self.distance * (self.yfov * 0.5).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * per_pixel;
    }

    /// Zooms by wheel `steps` (positive = closer); in fly mode, moves forward.
    pub fn zoom(&mut self, steps: f32) {
        match self.mode {
            CameraMode::Orbit => {
                self.distance =
                    (self.distance * 0.9f32.powf(steps)).clamp(self.scale * 0.02, self.scale * 50.0)
            }
            CameraMode::Fly => self.target += self.forward() * steps * self.scale * 0.1,
        }
    }

    /// Moves for `seconds` along the camera's axes: `dir` is (right, up, forward) in
    /// -1..1 each (W/A/S/D/Q/E); `fast` triples the speed.
    pub fn fly(&mut self, dir: Vec3, seconds: f32, fast: bool) {
        let (right, up) = self.basis();
        let speed = self.scale * if fast { 1.5 } else { 0.5 };
        let d = (right * dir.x + up * dir.y + self.forward() * dir.z) * speed * seconds;
        self.target += d;
    }

    /// The protok-scene camera for this state.
    pub fn camera(&self) -> Camera {
        let eye = self.eye();
        let far = self.distance + self.scale * 4.0;
        let near = (self.distance - self.scale * 2.0).max(far * 1e-4).max(1e-3);
        let mut c = Camera::look_at(eye, self.target, self.yfov, near, far);
        if self.pitch.abs() > 1.55 {
            // look_at's up (+Y) degenerates near the poles: build the frame from the basis.
            let (right, up) = self.basis();
            c.world = Mat4::from_cols(
                right.extend(0.0),
                up.extend(0.0),
                (-self.forward()).extend(0.0),
                eye.extend(1.0),
            );
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> CameraRig {
        CameraRig::for_scene(&protok_scene::builtin::scene("teapot").unwrap())
    }

    #[test]
    fn starts_at_the_scene_camera() {
        let s = protok_scene::builtin::scene("teapot").unwrap();
        let r = CameraRig::for_scene(&s);
        let want = s.default_camera().eye();
        assert!(
            (r.eye() - want).length() < 1e-3 * want.length(),
            "{} vs {want}",
            r.eye()
        );
    }

    #[test]
    fn orbit_keeps_the_distance_to_the_target() {
        let mut r = rig();
        let (t, d) = (r.target, r.distance);
        r.drag_turn(120.0, -40.0);
        assert_eq!(r.target, t);
        assert!(((r.eye() - t).length() - d).abs() < 1e-4);
    }

    #[test]
    fn fly_turns_in_place_and_moves_forward() {
        let mut r = rig();
        r.mode = CameraMode::Fly;
        let eye = r.eye();
        r.drag_turn(200.0, 30.0);
        assert!((r.eye() - eye).length() < 1e-4);
        let f = r.forward();
        r.fly(Vec3::Z, 1.0, false);
        let moved = r.eye() - eye;
        assert!((moved.normalize() - f).length() < 1e-4);
        assert!((moved.length() - r.scale * 0.5).abs() < 1e-4);
    }

    #[test]
    fn pitch_is_limited_and_the_camera_stays_finite() {
        let mut r = rig();
        r.drag_turn(0.0, -1e6);
        assert!(r.pitch <= PITCH_LIMIT);
        let c = r.camera();
        assert!(c.view().is_finite());
    }
}

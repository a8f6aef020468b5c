//! The window: winit for events, egui-winit to turn them into egui input, softbuffer to
//! show the picture protok rendered. Nothing here draws: [`Viewer::frame`] does.
use crate::script::{Runner, Script, Step};
use crate::{Options, Viewer};
use std::num::NonZeroU32;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

/// How the window opens.
#[derive(Clone, Debug)]
pub struct WindowOptions {
    /// The viewer's options.
    pub viewer: Options,
    /// Initial inner size in pixels.
    pub size: (u32, u32),
    /// A script to run (see [`crate::script`]); the window closes when it ends.
    pub script: Option<PathBuf>,
}

struct Shown {
    window: Rc<Window>,
    surface: softbuffer::Surface<Rc<Window>, Rc<Window>>,
    egui: egui_winit::State,
    info: egui::ViewportInfo,
}

struct App {
    viewer: Viewer,
    script: Option<Runner>,
    size: (u32, u32),
    shown: Option<Shown>,
    result: Result<(), String>,
}

impl App {
    fn fail(&mut self, el: &ActiveEventLoop, e: String) {
        if self.result.is_ok() {
            self.result = Err(e);
        }
        el.exit();
    }

    fn open(&mut self, el: &ActiveEventLoop) -> Result<(), String> {
        let attrs = Window::default_attributes()
            .with_title("protok view")
            .with_inner_size(winit::dpi::PhysicalSize::new(self.size.0, self.size.1));
        let window = Rc::new(
            el.create_window(attrs)
                .map_err(|e| format!("cannot open a window: {e}"))?,
        );
        let context = softbuffer::Context::new(window.clone())
            .map_err(|e| format!("cannot show pixels in the window: {e}"))?;
        let surface = softbuffer::Surface::new(&context, window.clone())
            .map_err(|e| format!("cannot show pixels in the window: {e}"))?;
        let egui = egui_winit::State::new(
            self.viewer.egui().clone(),
            egui::ViewportId::ROOT,
            &*window,
            Some(window.scale_factor() as f32),
            None,
            Some(8192),
        );
        let mut info = egui::ViewportInfo::default();
        egui_winit::update_viewport_info(&mut info, self.viewer.egui(), &window, true);
        self.shown = Some(Shown {
            window,
            surface,
            egui,
            info,
        });
        Ok(())
    }

    fn redraw(&mut self, el: &ActiveEventLoop) -> Result<(), String> {
        let Some(s) = self.shown.as_mut() else {
            return Ok(());
        };
        let inner = s.window.inner_size();
        let (w, h) = (inner.width.max(1), inner.height.max(1));
        egui_winit::update_viewport_info(&mut s.info, self.viewer.egui(), &s.window, false);
        let mut input = s.egui.take_egui_input(&s.window);
        input
            .viewports
            .insert(egui::ViewportId::ROOT, s.info.clone());
        let out = self.viewer.frame(input, (w, h))?;
        s.egui.handle_platform_output(&s.window, out);
        let t = Instant::now();
        let img = self.viewer.window_image().ok_or("no frame")?;
        let rgba = img.read_rgba8();
        let (nw, nh) = (
            NonZeroU32::new(img.width()).ok_or("empty frame")?,
            NonZeroU32::new(img.height()).ok_or("empty frame")?,
        );
        s.surface
            .resize(nw, nh)
            .map_err(|e| format!("window surface: {e}"))?;
        let mut buf = s
            .surface
            .buffer_mut()
            .map_err(|e| format!("window surface: {e}"))?;
        for (dst, p) in buf.iter_mut().zip(rgba.chunks_exact(4)) {
            *dst = (p[0] as u32) << 16 | (p[1] as u32) << 8 | p[2] as u32;
        }
        buf.present().map_err(|e| format!("window surface: {e}"))?;
        self.viewer.note_present(t.elapsed().as_secs_f64());
        for m in self.viewer.take_messages() {
            println!("protok view: {m}");
        }
        if let Some(r) = self.script.as_mut() {
            let step = r.after_frame(&mut self.viewer);
            for m in self.viewer.take_messages() {
                println!("protok view: {m}");
            }
            if step? == Step::Quit {
                el.exit();
            }
        }
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.shown.is_none() {
            if let Err(e) = self.open(el) {
                self.fail(el, e);
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(s) = self.shown.as_mut() else {
            return;
        };
        let _ = s.egui.on_window_event(&s.window, &event);
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(el) {
                    self.fail(el, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        // Render continuously: the frame time on screen is live, and reloads show at once.
        if let Some(s) = &self.shown {
            s.window.request_redraw();
        }
    }
}

/// Opens the window and runs until it is closed (or the script ends).
pub fn run(o: WindowOptions) -> Result<(), String> {
    let script = o.script.as_deref().map(Script::load).transpose()?;
    let viewer = Viewer::new(&o.viewer)?;
    let event_loop = EventLoop::new().map_err(|e| {
        format!("cannot connect to a display ({e}); protok view needs a desktop session (or Xvfb)")
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        viewer,
        script: script.map(Runner::new),
        size: o.size,
        shown: None,
        result: Ok(()),
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| format!("window: {e}"))?;
    app.result
}

//! Screenshots of the window: a PNG export of the views, or the `--screenshot` run of CI. egui
//! hands the picture to a callback after the frame is rendered; the app polls for it.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use egui::Rect;

/// A screenshot being waited for.
pub struct PendingShot {
    /// Where the PNG goes.
    pub path: PathBuf,
    /// The part of the window to keep (None: all of it).
    crop: Option<Rect>,
    /// Close the app once written (the `--screenshot` option).
    pub then_close: bool,
    /// Filled by egui's callback.
    slot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
}

impl PendingShot {
    /// Asks egui for a screenshot of the frame being drawn.
    pub fn request(
        ctx: &egui::Context,
        path: PathBuf,
        crop: Option<Rect>,
        then_close: bool,
    ) -> Self {
        let slot: Arc<Mutex<Option<Arc<egui::ColorImage>>>> = Arc::new(Mutex::new(None));
        let filler = slot.clone();
        let repaint = ctx.clone();
        ctx.request_screenshot(move |image| {
            if let Ok(mut s) = filler.lock() {
                *s = Some(image);
            }
            repaint.request_repaint();
        });
        PendingShot {
            path,
            crop,
            then_close,
            slot,
        }
    }

    /// The picture, cropped, once it has arrived.
    pub fn take(&self, ctx: &egui::Context) -> Option<egui::ColorImage> {
        let image = self.slot.lock().ok().and_then(|mut s| s.take())?;
        Some(match self.crop {
            Some(rect) => crop_image(&image, rect, ctx.pixels_per_point()),
            None => (*image).clone(),
        })
    }
}

/// The part of a screenshot under `rect` (logical points), clamped to the image.
fn crop_image(image: &egui::ColorImage, rect: Rect, ppp: f32) -> egui::ColorImage {
    let [w, h] = image.size;
    let x0 = ((rect.min.x * ppp).max(0.0) as usize).min(w);
    let y0 = ((rect.min.y * ppp).max(0.0) as usize).min(h);
    let x1 = ((rect.max.x * ppp).max(0.0) as usize).clamp(x0, w);
    let y1 = ((rect.max.y * ppp).max(0.0) as usize).clamp(y0, h);
    if x1 == x0 || y1 == y0 {
        return image.clone();
    }
    image.region_by_pixels([x0, y0], [x1 - x0, y1 - y0])
}

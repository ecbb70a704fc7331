//! The view transform: where the image lies on the screen.

use egui::{vec2, Pos2, Rect, Vec2};

/// Screen placement of the image: screen = canvas.min + offset + image · zoom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewTransform {
    /// Screen points per image pixel.
    pub zoom: f32,
    /// Position of image pixel (0, 0)'s corner relative to the canvas's top-left, points.
    pub offset: Vec2,
}

impl Default for ViewTransform {
    fn default() -> Self {
        ViewTransform {
            zoom: 1.0,
            offset: Vec2::ZERO,
        }
    }
}

impl ViewTransform {
    pub fn to_screen(&self, canvas: Rect, p: [f32; 2]) -> Pos2 {
        canvas.min + self.offset + vec2(p[0], p[1]) * self.zoom
    }

    pub fn to_image(&self, canvas: Rect, s: Pos2) -> [f32; 2] {
        let v = (s - canvas.min - self.offset) / self.zoom;
        [v.x, v.y]
    }

    /// The whole image in the canvas, centred.
    pub fn fit(&mut self, canvas: Rect, size: (usize, usize)) {
        let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
        self.zoom = (canvas.width() / w).min(canvas.height() / h) * 0.97;
        self.offset = (canvas.size() - vec2(w, h) * self.zoom) / 2.0;
    }

    /// Zooms by `factor` keeping the image point under `anchor` in place.
    pub fn zoom_at(&mut self, canvas: Rect, anchor: Pos2, factor: f32) {
        let p = self.to_image(canvas, anchor);
        self.zoom = (self.zoom * factor).clamp(0.01, 64.0);
        self.offset = anchor - canvas.min - vec2(p[0], p[1]) * self.zoom;
    }

    /// One image pixel per physical pixel, keeping the canvas centre in place.
    pub fn one_to_one(&mut self, canvas: Rect, pixels_per_point: f32) {
        let c = canvas.center();
        let f = (1.0 / pixels_per_point) / self.zoom;
        self.zoom_at(canvas, c, f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::pos2;

    fn canvas() -> Rect {
        Rect::from_min_size(pos2(30.0, 50.0), vec2(800.0, 500.0))
    }

    #[test]
    fn image_and_screen_coordinates_are_inverse() {
        let v = ViewTransform {
            zoom: 0.37,
            offset: vec2(-12.0, 41.5),
        };
        let p = [123.25, 456.5];
        let q = v.to_image(canvas(), v.to_screen(canvas(), p));
        assert!(
            (q[0] - p[0]).abs() < 1e-3 && (q[1] - p[1]).abs() < 1e-3,
            "{q:?}"
        );
    }

    #[test]
    fn fit_centres_the_whole_image() {
        let mut v = ViewTransform::default();
        v.fit(canvas(), (1600, 500));
        let (a, b) = (
            v.to_screen(canvas(), [0.0, 0.0]),
            v.to_screen(canvas(), [1600.0, 500.0]),
        );
        assert!(canvas().contains(a) && canvas().contains(b));
        // Limited by the width: 97 % of it, centred both ways.
        assert!(((b.x - a.x) - 0.97 * 800.0).abs() < 1e-3);
        let c = canvas().center();
        assert!(((a.x + b.x) / 2.0 - c.x).abs() < 1e-3 && ((a.y + b.y) / 2.0 - c.y).abs() < 1e-3);
    }

    #[test]
    fn zoom_keeps_the_anchor_and_one_to_one_is_one_pixel() {
        let mut v = ViewTransform::default();
        v.fit(canvas(), (4000, 3000));
        let anchor = pos2(300.0, 200.0);
        let under = v.to_image(canvas(), anchor);
        v.zoom_at(canvas(), anchor, 3.0);
        let now = v.to_image(canvas(), anchor);
        assert!((now[0] - under[0]).abs() < 1e-2 && (now[1] - under[1]).abs() < 1e-2);
        v.one_to_one(canvas(), 2.0);
        assert!(
            (v.zoom - 0.5).abs() < 1e-6,
            "half a point per pixel at 2 pixels per point"
        );
    }
}

//! Every colour the editor draws with, in one place (egui's theme colours aside).

use egui::Color32;

/// Hints and information: what to do next, what happened.
pub const INFO: Color32 = Color32::from_rgb(200, 220, 255);
/// Something worked but not fully (an empty map, a failed autosave).
pub const WARNING: Color32 = Color32::from_rgb(240, 200, 90);
/// Something failed.
pub const ERROR: Color32 = Color32::from_rgb(255, 120, 100);

/// The quad, its corners and their labels.
pub const QUAD: Color32 = Color32::from_rgb(255, 210, 60);
/// The shadow a draft quad was found from (premultiplied blue, a third opaque).
pub const SHADOW_OVERLAY: Color32 = Color32::from_rgba_premultiplied(20, 40, 90, 90);
/// Fill of a quad corner's handle.
pub const HANDLE_FILL: Color32 = Color32::from_black_alpha(160);
/// Corners placed so far and the rubber band to the cursor.
pub const PLACING: Color32 = Color32::WHITE;
pub const PLACING_OUTLINE: Color32 = Color32::BLACK;
/// The plate under a corner's label.
pub const LABEL_PLATE: Color32 = Color32::from_black_alpha(170);

/// The mask overlay's tint (sRGB, drawn by the shader).
pub const MASK_OVERLAY: [f32; 3] = [1.0, 0.25, 0.35];

/// The brush outline: a light line on a dark one, readable on any image.
pub const BRUSH: Color32 = Color32::WHITE;
pub const BRUSH_SHADOW: Color32 = Color32::from_black_alpha(150);
/// Where the brush's hardness ramp starts (premultiplied white at 90/255).
pub const BRUSH_INNER: Color32 = Color32::from_rgba_premultiplied(90, 90, 90, 90);

/// The canvas with no document.
pub const EMPTY_CANVAS: Color32 = Color32::from_gray(30);
/// Text on the empty canvas and over a view not computed yet.
pub const CANVAS_TEXT: Color32 = Color32::GRAY;
/// Darkens the image under the depth and symmetry-map views.
pub const VIEW_SHADE: Color32 = Color32::from_black_alpha(190);
/// Outline of a map's frame.
pub const FRAME_OUTLINE: Color32 = Color32::from_gray(120);
/// The veil over the canvas while a file is dragged over the window, and its text.
pub const DROP_VEIL: Color32 = Color32::from_black_alpha(120);
pub const DROP_TEXT: Color32 = Color32::WHITE;

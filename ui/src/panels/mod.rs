//! The panels around the canvas: the menu bar, the side panel (tools, the layers and their
//! looks, the selected layer's glass, the caustic's parameters with their paper-terms tooltips, view, export), the status bar and notices,
//! and the prompts. Each is a function of the plain state it is given (its signature says
//! which) that returns the [`Intent`](crate::intent::Intent)s of this frame's clicks and
//! drags; the app carries them out.

mod glass;
mod layers;
pub mod menu;
mod params;
pub mod prompts;
pub mod side;
mod sliders;
pub mod status;

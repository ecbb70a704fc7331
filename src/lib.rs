//! The caustics engine: *Depicting Procedural Caustics in Single Images*
//! (Gutierrez et al., SIGGRAPH Asia 2008) as a library with no UI and no command line: the
//! `caustics` binary in `ui/` holds both.
//!
//! One module per stage of the paper, each a pure function of its inputs, plus the
//! cached, cancellable [`pipeline`] that chains them for the editor's worker and the CLI
//! over the edit model of [`edit`]:
//!
//! 1. [`depth`] (paper 3.1): luminance of the object, bilateral filter, reshaping.
//! 2. [`symmetry`] (paper 3.2, eq. 1, appendix A): log-Gabor phase symmetry map `S`.
//! 3. [`projection`] (paper 3.3): the homography that warps `S` onto the user's quad, `S'`.
//! 4. [`composite`] (eq. 2, 3): `Lc = L + Σ αᵢ S'ᵢ` on linear luminance.
//!
//! Images are kept as linear-light `f32` throughout ([`raster`]); [`io`] decodes and encodes
//! files, [`project`] is the versioned `.caustics` project format, and [`shadow`] proposes
//! the quad from the object's cast shadow.

pub mod composite;
pub mod control;
pub mod depth;
pub mod edit;
pub mod error;
pub mod fft;
pub mod glass;
pub mod io;
pub mod lens;
pub mod pipeline;
pub mod project;
pub mod projection;
pub mod raster;
pub mod shadow;
pub mod symmetry;

pub use error::{Error, Result};
pub use raster::{Image, Plane, Rect};

//! "Find shadow" in the quad tool: the quad proposed from the object's cast shadow
//! ([`caustics::shadow`]), set as a draft the user adjusts by dragging its corners.

use super::EditorApp;
use crate::document::Edit;
use crate::state::Level;
use caustics::shadow::{find_shadow, ShadowParams};
use std::sync::Arc;

impl EditorApp {
    /// Looks for the shadow in the opaque photograph (the depth source when there is one)
    /// under the mask and sets the quad it gives as the draft, one undo step. `follow`: the
    /// mask changed under a draft quad; where no shadow is found then, the quad stays.
    ///
    /// It runs on this thread: on the analysis copy (≤ 512 px a side) it takes tens of
    /// milliseconds even on a 12 MP photo (`caustics bench`), one frame's hitch on a click.
    pub(super) fn find_shadow(&mut self, follow: bool) {
        let Some(d) = self.doc.as_mut() else { return };
        let photo = d.depth_source.clone().unwrap_or_else(|| d.image.clone());
        match find_shadow(&photo, &d.mask, &ShadowParams::default()) {
            Ok(Ok(found)) => {
                d.apply(Edit::SetDraftQuad {
                    quad: found.quad,
                    shadow: Some(Arc::new(found.mask.clone())),
                });
                if !follow {
                    self.notify(
                        Level::Info,
                        format!(
                            "shadow found: running {:.0}° from the base, confidence {:.2}; \
                             drag the corners to adjust",
                            found.direction_deg, found.confidence
                        ),
                    );
                }
            }
            Ok(Err(why)) => {
                let text = if follow {
                    format!("the draft quad stays: {why}")
                } else {
                    why.to_string()
                };
                self.notify(Level::Warning, text);
            }
            Err(e) => self.notify(Level::Warning, e.to_string()),
        }
    }
}

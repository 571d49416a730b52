//! The identity decisions a frame takes (births, links, merges, re-identifications, ends...),
//! reported in the order taken.

use serde::Serialize;

/// What happened to an identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// A pedestrian started (from the view track named).
    Birth,
    /// A pedestrian that had ended came back (from the view track named) with its old id.
    Return,
    /// A young pedestrian was recognised by its colour signature as one that had ended, and
    /// took that one's id (`other`: the id it had).
    Reidentify,
    /// A view track joined a pedestrian.
    Link,
    /// A view track left its pedestrian (it drifted away from it).
    Break,
    /// The pedestrian was found to be the same person as `other` and joined it.
    Merge,
    /// No view supported the pedestrian for too long.
    End,
}

/// One identity decision: who, which view track, and for merges the pedestrian kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IdentityEvent {
    pub kind: EventKind,
    pub pedestrian: u32,
    pub view: Option<u16>,
    pub track_id: Option<u32>,
    pub other: Option<u32>,
}

impl IdentityEvent {
    /// A decision about `pedestrian`, from view `view`'s track `track_id` if one made it.
    pub(crate) fn new(kind: EventKind, pedestrian: u32, view: Option<usize>, track_id: Option<u32>) -> IdentityEvent {
        IdentityEvent {
            kind,
            pedestrian,
            view: view.map(|v| v as u16),
            track_id,
            other: None,
        }
    }
}

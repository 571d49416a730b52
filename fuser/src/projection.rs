//! Every pedestrian's fused position projected back into every view (the paper's last step):
//! its feet and box in the image and its distance from the camera, for the ghost check, the
//! trackers' feedback and the boxes reported per view.

use crowdtrack_shared::geometry::{BBox, GroundPoint, TsaiCamera};

use crate::frame::FrameContext;
use crate::identity::roster::Roster;

/// A pedestrian's place in one view.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projection {
    /// Its feet in the image (pixels).
    pub foot: [f64; 2],
    pub bbox: BBox,
    /// Its ground distance from the view's camera (metres).
    pub depth: f64,
    /// The view track linked to it and that track's observation.
    pub linked: Option<(u32, usize)>,
}

/// Every pedestrian's place in every view this frame.
#[derive(Debug)]
pub(crate) struct Projections {
    /// Each camera's centre projected straight down onto the ground (metres).
    camera_feet: Vec<GroundPoint>,
    /// Per pedestrian and view (`k * views + v`): where it is in that view this frame.
    pub all: Vec<Option<Projection>>,
}

impl Projections {
    /// Nothing projected yet into these cameras' views.
    pub fn new(cameras: &[TsaiCamera]) -> Projections {
        let camera_feet = cameras
            .iter()
            .map(|c| {
                let o = c.centre();
                GroundPoint::new(o.x / 1000.0, o.y / 1000.0)
            })
            .collect();
        Projections {
            camera_feet,
            all: Vec::new(),
        }
    }

    /// Every pedestrian's box in every view whose image holds its feet, and its distance from
    /// that view's camera on the ground (metres): for the ghost check, the boxes written per
    /// view and the feedback.
    pub fn project_all(&mut self, ctx: &FrameContext, roster: &Roster) {
        let nv = ctx.views.len();
        self.all.clear();
        for p in &roster.pedestrians {
            for (v, view) in ctx.views.iter().enumerate() {
                let linked = roster
                    .links
                    .view(v)
                    .iter()
                    .find(|l| l.pedestrian == Some(p.id) && l.near())
                    .and_then(|l| l.observation.map(|o| (l.track_id, o)));
                let proj = view.project(&p.position).filter(|q| view.in_image(q)).and_then(|foot| {
                    let bbox = match linked.map(|(_, o)| &ctx.observations[o]) {
                        Some(o) if o.box_h > 0.0 && o.box_w > 0.0 => {
                            let (w, h) = (o.box_w as f64, o.box_h as f64);
                            Some(BBox::new(foot.x - w / 2.0, foot.y - h, w, h))
                        }
                        _ => view.person_box(&p.position, ctx.config.person_height_m, ctx.config.box_aspect),
                    }?;
                    Some(Projection {
                        foot: [foot.x, foot.y],
                        bbox,
                        depth: p.position.distance(&self.camera_feet[v]),
                        linked,
                    })
                });
                self.all.push(proj);
            }
        }
        debug_assert_eq!(self.all.len(), roster.pedestrians.len() * nv);
    }
}

//! What a fuser-role stage waits for, frame by frame: every view's particle sets of frame t (and
//! its tracks' colour signatures, from views whose tracker sends them) and, from its second
//! frame on while a simulator publishes, the simulator's samples made from the tracks of the
//! frame fused before t. The simulator labels them with that frame + 1, which is t unless frames
//! were skipped in between (a live run under overload): then they are still the newest
//! prediction there is, one frame step ahead of the last fused frame. Messages are gathered as
//! they arrive; frames come out in order once complete.

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::ipc;

use super::ports::{Inbox, Received};
use super::runtime::{StageError, StageRuntime};
use super::streams::{AppearanceStream, ParticlesStream, SamplesStream};

/// One frame's inputs, complete.
pub struct FusionFrame {
    pub frame: u32,
    /// Every view's particle sets, in view order.
    pub views: Vec<Received<ParticlesStream>>,
    /// Every view's colour signatures, in view order (`None`: the view's tracker sends none).
    pub appearance: Vec<Option<Received<AppearanceStream>>>,
    /// The simulator's samples for this frame, if it has sent any.
    pub samples: Option<Received<SamplesStream>>,
    /// The earliest source stamp of the views' messages (the frame's end-to-end origin).
    pub source_ns: u64,
    /// When the last of the views' messages arrived.
    pub received_ns: u64,
}

/// The particle inboxes of every view and the samples inbox, with what arrived so far. Its
/// methods take `&self` (the state is in cells), so a stage can wait on its listeners while its
/// handler receives.
pub struct FusionInputs {
    names: Vec<String>,
    particles: Vec<Inbox<ParticlesStream>>,
    appearance: Vec<Inbox<AppearanceStream>>,
    samples: Inbox<SamplesStream>,
    pending: RefCell<BTreeMap<u32, Vec<PendingView>>>,
    pending_samples: RefCell<BTreeMap<u32, Received<SamplesStream>>>,
    first_frame: Cell<Option<u32>>,
    /// The last frame taken out by [`FusionInputs::next`].
    last_taken: Cell<Option<u32>>,
    /// Messages for a frame fused already, or a second one for the same frame and view (a
    /// restarted stage's stand-in answering a frame the stage had sent): dropped.
    duplicates: Cell<u64>,
}

/// What arrived of one view for one frame.
#[derive(Default)]
struct PendingView {
    particles: Option<Received<ParticlesStream>>,
    appearance: Option<Received<AppearanceStream>>,
}

/// Frame `frame`'s entry, made if new.
fn slot(pending: &mut BTreeMap<u32, Vec<PendingView>>, frame: u32, views: usize) -> &mut Vec<PendingView> {
    pending
        .entry(frame)
        .or_insert_with(|| (0..views).map(|_| PendingView::default()).collect())
}

impl FusionInputs {
    /// Opens the particles and signatures of every view in `names` (view index = position) and
    /// the samples.
    pub fn open(rt: &StageRuntime, names: &[String]) -> Result<FusionInputs, StageError> {
        Ok(FusionInputs {
            names: names.to_vec(),
            particles: (0..names.len())
                .map(|v| rt.inbox(Some(v as u16)))
                .collect::<Result<_, _>>()?,
            appearance: (0..names.len())
                .map(|v| rt.inbox(Some(v as u16)))
                .collect::<Result<_, _>>()?,
            samples: rt.inbox(None)?,
            pending: RefCell::new(BTreeMap::new()),
            pending_samples: RefCell::new(BTreeMap::new()),
            first_frame: Cell::new(None),
            last_taken: Cell::new(None),
            duplicates: Cell::new(0),
        })
    }

    /// The listeners to wake the stage on.
    pub fn listeners(&self) -> Vec<&Listener<ipc::Service>> {
        let mut l: Vec<_> = self.particles.iter().map(|p| p.listener()).collect();
        l.extend(self.appearance.iter().map(|a| a.listener()));
        l.push(self.samples.listener());
        l
    }

    /// Takes everything off the queues, recording each edge. A particle message whose record
    /// count does not match its header is an error naming the view and frame.
    pub fn receive(&self, rt: &StageRuntime) -> Result<(), StageError> {
        while let Some(s) = self.samples.receive()? {
            if !s.is_end() {
                rt.arrived(None, &s)?;
                let frame = s.header().stream.frame;
                let mut pending = self.pending_samples.borrow_mut();
                if self.fused(frame) || pending.contains_key(&frame) {
                    self.duplicate("samples", frame);
                } else {
                    pending.insert(frame, s);
                }
            }
        }
        // Signatures first: a tracker sends them before its particles, so a frame whose
        // particles are here has its signatures here too.
        for (v, inbox) in self.appearance.iter().enumerate() {
            while let Some(msg) = inbox.receive()? {
                if msg.is_end() {
                    continue;
                }
                rt.arrived(Some(v as u16), &msg)?;
                self.hold(msg.header().frame, v, msg, |p| &mut p.appearance);
            }
        }
        for (v, inbox) in self.particles.iter().enumerate() {
            while let Some(msg) = inbox.receive()? {
                if msg.is_end() {
                    continue;
                }
                let h = *msg.header();
                let expected = h.trackers as usize * h.particles_per_tracker as usize;
                if msg.records().len() != expected {
                    return Err(StageError::stage(format!(
                        "view {}: frame {}: {} particles for {} trackers of {}",
                        self.names[v],
                        h.stream.frame,
                        msg.records().len(),
                        h.trackers,
                        h.particles_per_tracker
                    )));
                }
                rt.arrived(Some(v as u16), &msg)?;
                if self.first_frame.get().is_none() {
                    self.first_frame.set(Some(h.stream.frame));
                }
                self.hold(h.stream.frame, v, msg, |p| &mut p.particles);
            }
        }
        Ok(())
    }

    /// Whether `frame` was fused already.
    fn fused(&self, frame: u32) -> bool {
        self.last_taken.get().is_some_and(|t| frame <= t)
    }

    fn duplicate(&self, what: &str, frame: u32) {
        self.duplicates.set(self.duplicates.get() + 1);
        eprintln!("{what}: frame {frame}: a second message for a frame fused or held already: dropped");
    }

    /// Holds `msg` in view `v`'s `field` of `frame`, unless that frame was fused or the field
    /// holds one already: then it is a duplicate, dropped and counted.
    fn hold<T>(&self, frame: u32, v: usize, msg: T, field: impl FnOnce(&mut PendingView) -> &mut Option<T>) {
        if self.fused(frame) {
            return self.duplicate(&self.names[v], frame);
        }
        let mut pending = self.pending.borrow_mut();
        let entry = field(&mut slot(&mut pending, frame, self.particles.len())[v]);
        if entry.is_some() {
            self.duplicate(&self.names[v], frame);
        } else {
            *entry = Some(msg);
        }
    }

    /// The oldest frame whose inputs are all there, taken out; `None` while it must wait.
    pub fn next(&self) -> Option<FusionFrame> {
        let mut pending = self.pending.borrow_mut();
        let mut pending_samples = self.pending_samples.borrow_mut();
        let (&frame, views) = pending.iter().next()?;
        // The samples made from the last fused frame's tracks (none before the first).
        let samples_label = self.last_taken.get().map(|t| t.wrapping_add(1));
        let needs_samples = self.samples.publishers() > 0 && samples_label.is_some() && !self.samples.ended();
        let complete = views
            .iter()
            .zip(&self.appearance)
            .all(|(p, a)| p.particles.is_some() && (p.appearance.is_some() || a.publishers() == 0 || a.ended()));
        if !complete || (needs_samples && !samples_label.is_some_and(|l| pending_samples.contains_key(&l))) {
            return None;
        }
        let (views, appearance): (Vec<_>, Vec<_>) = pending
            .remove(&frame)?
            .into_iter()
            .map(|p| (p.particles.expect("checked complete"), p.appearance))
            .unzip();
        // Samples of older frames can no longer be used.
        let label = samples_label.unwrap_or(frame);
        while pending_samples.first_key_value().is_some_and(|(&f, _)| f < label) {
            pending_samples.pop_first();
        }
        let samples = pending_samples.remove(&label);
        self.last_taken.set(Some(frame));
        let source_ns = views
            .iter()
            .map(|m| m.header().stream.stamps.source_ns)
            .min()
            .unwrap_or(0);
        let received_ns = views.iter().map(|m| m.received_ns).max().unwrap_or(0);
        Some(FusionFrame {
            frame,
            views,
            appearance,
            samples,
            source_ns,
            received_ns,
        })
    }

    /// Whether every view has ended and every frame was taken.
    pub fn finished(&self) -> bool {
        self.particles.iter().all(|p| p.ended()) && self.pending.borrow().is_empty()
    }

    /// The first frame any view sent.
    pub fn first_frame(&self) -> Option<u32> {
        self.first_frame.get()
    }

    /// Input messages lost on the way (sequence gaps).
    pub fn lost(&self) -> u64 {
        self.particles.iter().map(|p| p.lost()).sum::<u64>()
            + self.appearance.iter().map(|a| a.lost()).sum::<u64>()
            + self.samples.lost()
            + self.duplicates.get()
    }
}

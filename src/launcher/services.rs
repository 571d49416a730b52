//! The run's shared memory: its iceoryx2 services, the check that its frames fit in
//! /dev/shm before anything is allocated, and the removal of what dead runs left behind.

use std::path::Path;
use std::time::Duration;

use anyhow::bail;
use crowdtrack_shared::transport::{
    FramesStream, RunPrefix, RunState, ServiceSettings, Side, StreamKind, StreamServices, TimingStream, TransportPlan,
    remove_dead_run, scan_runs,
};
use crowdtrack_shared::with_record_stream;
use iceoryx2::prelude::*;

use super::pipeline::Pipeline;

/// Creates every service of the run with the settings of [`ServiceSettings::of`].
pub(super) fn create_services(
    node: &Node<ipc::Service>,
    prefix: &RunPrefix,
    pipeline: &Pipeline,
    sizes: &[(u32, u32)],
    stages: usize,
) -> anyhow::Result<Vec<StreamServices>> {
    let skip = pipeline.stages.iter().any(|s| s.skip_frames);
    let plan_for = |bytes: usize| TransportPlan {
        stages,
        max_in_flight: pipeline.max_in_flight,
        frame_bytes: bytes,
        frames_may_be_skipped: skip,
    };
    // Every stream, in wire order: the per-view ones for each view, then the run-wide ones.
    let create = |kind: StreamKind, view: Option<u16>, plan: &TransportPlan| -> anyhow::Result<StreamServices> {
        let settings = ServiceSettings::of(kind, plan);
        Ok(match kind {
            StreamKind::Frames => StreamServices::create::<FramesStream>(node, prefix, view, &settings)?,
            StreamKind::Timing => StreamServices::create::<TimingStream>(node, prefix, view, &settings)?,
            _ => with_record_stream!(
                kind,
                StreamServices::create(node, prefix, view, &settings),
                unreachable!("frames and timing are created above")
            )?,
        })
    };
    let mut services = Vec::new();
    for (v, &(w, h)) in sizes.iter().enumerate() {
        let plan = plan_for(w as usize * h as usize * 3);
        for kind in StreamKind::ALL.into_iter().filter(|k| k.per_view()) {
            services.push(create(kind, Some(v as u16), &plan)?);
        }
    }
    let plan = plan_for(0);
    for kind in StreamKind::ALL.into_iter().filter(|k| !k.per_view()) {
        services.push(create(kind, None, &plan)?);
    }
    // A shadow stage's outputs, on their own services that only the launcher reads.
    for spec in pipeline.stages.iter().filter(|s| s.shadow) {
        for &kind in &spec.outputs {
            let each: Vec<Option<u16>> = if kind.per_view() {
                (0..sizes.len() as u16).map(Some).collect()
            } else {
                vec![None]
            };
            for view in each {
                let bytes = view.map_or(0, |v| sizes[v as usize].0 as usize * sizes[v as usize].1 as usize * 3);
                let settings = ServiceSettings::of(kind, &plan_for(bytes));
                let created = with_record_stream!(
                    kind,
                    StreamServices::create_side(node, prefix, view, Side::Shadow, &settings),
                    continue
                );
                services.push(created?);
            }
        }
    }
    Ok(services)
}

/// Removes the files of crowdtrack runs with no live process (as `crowdtrack cleanup` does,
/// nodeless runs after a minute); their prefixes.
pub(super) fn remove_dead_runs() -> Vec<String> {
    let mut removed = Vec::new();
    for r in scan_runs() {
        if r.state(Duration::from_secs(60)) == RunState::Dead && remove_dead_run(&r) > 0 {
            eprintln!(
                "removed {} file(s) ({:.1} MB) of dead run {} (its processes had all died)",
                r.files.len(),
                r.bytes as f64 / 1e6,
                r.prefix
            );
            removed.push(r.prefix);
        }
    }
    removed
}

/// Bytes of shared memory the frame services of a run take: iceoryx2 sizes each publisher's
/// data segment for every subscriber's queue and borrowed samples plus its own loans (measured:
/// 56 frames of 1.3 MB per view for 8 stages and 2 frames in flight).
pub fn frame_memory(sizes: &[(u32, u32)], stages: usize, max_in_flight: usize) -> u64 {
    let samples = (stages as u64 + 1) * (max_in_flight as u64 + 2 + 2) + 2;
    sizes.iter().map(|&(w, h)| w as u64 * h as u64 * 3 * samples).sum()
}

/// Fails before anything is allocated when the frames of the run cannot fit in `shm`.
pub(super) fn check_shared_memory(
    pipeline: &Pipeline,
    sizes: &[(u32, u32)],
    stages: usize,
    shm: &Path,
) -> anyhow::Result<()> {
    let need = frame_memory(sizes, stages, pipeline.max_in_flight);
    let Ok(path) = std::ffi::CString::new(shm.as_os_str().as_encoded_bytes()) else {
        return Ok(());
    };
    // SAFETY: statvfs writes into the struct we own; the path is a valid C string.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(path.as_ptr(), &mut st) } != 0 {
        return Ok(()); // no /dev/shm to ask: iceoryx2 reports what it cannot map
    }
    let free = st.f_bavail as u64 * st.f_frsize as u64;
    if need > free {
        bail!(
            "{}: the run's frames need about {} MB of shared memory ({} view(s), {} stage process(es), max_in_flight {}), and {} has {} MB free: lower max_in_flight, or run fewer stages or views",
            pipeline.path.display(),
            need >> 20,
            sizes.len(),
            stages,
            pipeline.max_in_flight,
            shm.display(),
            free >> 20
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_memory_is_estimated_and_checked_before_allocating() {
        // The measured case: 3 views of 768x576, 8 stages, 2 frames in flight: 74 MB a view.
        assert_eq!(frame_memory(&[(768, 576)], 8, 2), 56 * 768 * 576 * 3);
        let pipeline = Pipeline::parse(
            "max_in_flight = 64\n[[stage]]\nname = \"a\"\ncommand = \"x\"\n",
            Path::new("p.toml"),
        )
        .unwrap();
        check_shared_memory(&pipeline, &[(768, 576); 3], 8, Path::new("/dev/shm")).unwrap();
        // 16 views of 16384 x 16384: 400 TB, more than any /dev/shm holds.
        let e = check_shared_memory(&pipeline, &[(16384, 16384); 16], 40, Path::new("/dev/shm"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.toml: the run's frames need about") && e.contains("lower max_in_flight"),
            "{e}"
        );
    }
}

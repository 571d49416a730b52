//! One frame of the fuser: 3 views x 40 pedestrians x 100 particles with 200 samples each (the
//! issue's budget: well under 5 ms on one core), with and without the simulator's term.
use criterion::{Criterion, criterion_group, criterion_main};
use crowdtrack_shared::messages::{GroundSample, Particle};
use fuser::synthetic::{cameras, crowd_frame, inputs, rng};
use fuser::{FrameSamples, Fuser, FuserConfig};

fn scene(frame: u32, fuser: &Fuser, particles: &mut [Vec<Particle>], samples: &mut Vec<GroundSample>) {
    crowd_frame(fuser, 40, 100, frame, &mut rng(frame as u64), particles, samples);
}

fn bench(c: &mut Criterion) {
    for (name, delta) in [("with the simulator", 2.0 / 23.0), ("delta = 0", 0.0)] {
        let config = FuserConfig {
            delta,
            ..FuserConfig::default()
        };
        let mut fuser = Fuser::new(config, cameras(3));
        let (mut particles, mut samples) = (vec![Vec::new(); 3], Vec::new());
        for f in 1..=10 {
            scene(f, &fuser, &mut particles, &mut samples);
            fuser.step(
                f,
                &inputs(&particles, 100),
                FrameSamples {
                    samples: &samples,
                    per_pedestrian: 200,
                },
            );
        }
        assert_eq!(fuser.last_output().tracks.len(), 40);
        scene(11, &fuser, &mut particles, &mut samples);
        let mut frame = 11;
        c.bench_function(&format!("fuse one frame, 3 views x 40 x 100, {name}"), |b| {
            b.iter(|| {
                frame += 1;
                fuser
                    .step(
                        frame,
                        &inputs(&particles, 100),
                        FrameSamples {
                            samples: &samples,
                            per_pedestrian: 200,
                        },
                    )
                    .tracks
                    .len()
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! crowd-sim's ORCA against RVO2 2.0.3 itself: positions of every agent over the first 100
//! steps of RVO2's Circle (250 agents) and Blocks (100 agents, 4 obstacles) examples, and
//! every 10th step to 1000 where the crowds meet, from
//! fixtures written by `scripts/rvo2-python.sh scripts/rvo2/make_fixtures.py` (pyrvo).

use crowd_sim::scenarios::{Scenario, build};

/// Positions per recorded step (steps 0-100 every step, then every 10th to 1000).
fn fixture(name: &str) -> std::collections::BTreeMap<usize, Vec<(f32, f32)>> {
    let path = format!("{}/tests/fixtures/rvo2/{name}.csv", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut steps = std::collections::BTreeMap::<usize, Vec<(f32, f32)>>::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (step, agent): (usize, usize) = (f[0].parse().unwrap(), f[1].parse().unwrap());
        let v = steps.entry(step).or_default();
        assert_eq!(v.len(), agent);
        v.push((f[2].parse().unwrap(), f[3].parse().unwrap()));
    }
    steps
}

fn deviation(run: &crowd_sim::scenarios::ScenarioRun, expected: &[(f32, f32)]) -> f32 {
    assert_eq!(expected.len(), run.sim.num_agents());
    expected
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| (run.sim.position(i).x - x).abs().max((run.sim.position(i).y - y).abs()))
        .fold(0.0f32, f32::max)
}

/// Steps 1-100 must agree to 1e-3 (the requirement); later recorded steps are compared and
/// the first divergence reported.
fn compare(scenario: Scenario, name: &str, agents: usize) -> (f32, Option<usize>) {
    let reference = fixture(name);
    let last = *reference.keys().last().unwrap();
    let mut run = build(scenario, agents);
    let (mut worst, mut diverged) = (0.0f32, None);
    for step in 0..=last {
        if step > 0 {
            run.step();
        }
        let Some(expected) = reference.get(&step) else { continue };
        let d = deviation(&run, expected);
        if step <= 100 {
            worst = worst.max(d);
            assert!(d < 1e-3, "{name}: step {step} deviates from RVO2 by {d}");
        } else if d >= 1e-3 && diverged.is_none() {
            diverged = Some(step);
        }
    }
    eprintln!(
        "{name}: {agents} agents, largest deviation in steps 1-100 {worst:e}; first recorded step beyond 1e-3 up to {last}: {diverged:?}"
    );
    (worst, diverged)
}

#[test]
fn circle_matches_rvo2_for_100_steps() {
    compare(Scenario::Circle, "circle", 250);
}

#[test]
fn blocks_matches_rvo2_for_100_steps() {
    compare(Scenario::Blocks, "blocks", 100);
}

#[test]
fn the_comparison_notices_a_different_model() {
    // Negative control: a slightly shorter obstacle time horizon must leave RVO2's Blocks
    // trajectories within 100 steps, and a shorter agent horizon Circle's by step 1000.
    let reference = fixture("blocks");
    let mut run = build(Scenario::Blocks, 100);
    for i in 0..100 {
        run.sim.params_mut(i).time_horizon_obst = 4.5;
    }
    for _ in 0..100 {
        run.step();
    }
    assert!(deviation(&run, &reference[&100]) > 1e-3);
    let reference = fixture("circle");
    let mut run = build(Scenario::Circle, 250);
    for i in 0..250 {
        run.sim.params_mut(i).time_horizon = 9.0;
    }
    for _ in 0..1000 {
        run.step();
    }
    assert!(deviation(&run, &reference[&1000]) > 1e-3);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let run_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut run = build(Scenario::Blocks, 400);
            for _ in 0..150 {
                run.step();
            }
            run.sim.positions().to_vec()
        })
    };
    assert_eq!(run_with(1), run_with(2));
}

//! The simulation across crates: driven paths measured by the planners' evaluator, and planned
//! paths driven on the paper's field.

use roughplan::planners::{
    Distance, Evaluation, Limits, MetricKind, RrtStarConfig, dijkstra, evaluate, rrt_star,
};
use roughplan::sim::{ControllerConfig, Outcome, SimConfig, SimResult, simulate, simulate_batch};
use roughplan::terrain::nalgebra::{Point2, Point3};
use roughplan::terrain::process::GridOptions;
use roughplan::terrain::{
    ElevationGrid, Heightfield, Interpolation, SyntheticKind, Threads, read_point_cloud, synthetic,
};

/// The evaluator's sampling step for every comparison, metres.
const STEP: f64 = 0.1;

/// The planned and the driven path in the evaluator, both at [`STEP`].
fn planned_and_driven(
    plan: &[Point3<f64>],
    run: &SimResult,
    field: &Heightfield,
) -> (Evaluation, Evaluation) {
    let planned = evaluate(plan, field, Some(STEP)).unwrap();
    let driven = evaluate(&run.driven_path_resampled(STEP), field, Some(STEP)).unwrap();
    (planned, driven)
}

fn table_row(name: &str, run: &SimResult, planned: &Evaluation, driven: &Evaluation) -> String {
    format!(
        "| {name} | {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.0} / {:.0} | {:.1} / {:.1} | {:.3} / {:.3} | {:.1} | {:.1} |",
        run.outcome,
        planned.distance,
        driven.distance,
        planned.height_variation,
        driven.height_variation,
        planned.inclination_deg,
        driven.inclination_deg,
        planned.max_slope_deg,
        driven.max_slope_deg,
        run.cross_track.max,
        run.cross_track.mean,
        run.max_tilt_deg,
        run.duration
    )
}

const TABLE_HEADER: &str = "| path | outcome | distance (m) planned / driven | height (m) | inclination (deg) | max slope (deg) | cross-track max / mean (m) | max tilt (deg) | time (s) |\n|---|---|---|---|---|---|---|---|---|";

#[test]
fn a_driven_path_is_measured_like_a_planned_one() {
    let grid = synthetic(
        SyntheticKind::Incline { angle_deg: 8.0 },
        [16.0, 12.0],
        0.25,
        0,
    )
    .unwrap();
    let field = Heightfield::new(grid, Interpolation::Bilinear);
    let (start, goal) = (Point2::new(1.5, 1.5), Point2::new(13.0, 9.0));
    let plan = dijkstra(&field, (start, goal), &Distance, &Limits::none()).unwrap();
    assert!(plan.found);
    let run = simulate(&field, &plan.path, &SimConfig::new(1.0 / 120.0, 90.0)).unwrap();
    assert_eq!(run.outcome, Outcome::GoalReached);
    let (planned, driven) = planned_and_driven(&plan.path, &run, &field);
    println!(
        "{TABLE_HEADER}\n{}",
        table_row("8 deg plane", &run, &planned, &driven)
    );
    // The driven path ends within the goal tolerance and rounds off the grid path's kink, so
    // it is a little shorter, never longer.
    let tol = ControllerConfig::default().goal_tolerance;
    assert!(driven.distance > planned.distance - tol - 0.2, "{driven:?}");
    assert!(driven.distance < planned.distance, "{driven:?}");
    // On a plane the slope is the same everywhere: the slope metric is 4 x 8 degrees per
    // segment on both paths.
    assert!((driven.max_slope_deg - 8.0).abs() < 1e-6);
    for e in [&planned, &driven] {
        let per_segment = e.inclination_deg / (e.samples - 1) as f64;
        assert!((per_segment - 32.0).abs() < 1e-6, "{per_segment}");
    }
    // The evaluator and the trajectory agree on the driven length.
    assert!((driven.planar_length - run.distance_driven).abs() < 0.02 * run.distance_driven);
    // The unresampled driven path has one point per recorded sample.
    assert!(run.driven_path().len() > 5 * driven.samples / 2);
}

const PCD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/campinhoremaster3.pcd"
);
const START: (f64, f64) = (13.8, -4.1);
const GOAL: (f64, f64) = (-15.0, 1.25);

/// The paper's field at 0.3 m (preprocessed as in the paper), or `None` when absent.
fn paper_field() -> Option<Heightfield> {
    if !std::path::Path::new(PCD).exists() {
        println!("skipping: ../shared/data/campinhoremaster3.pcd not found");
        return None;
    }
    let cloud = read_point_cloud(PCD).unwrap();
    let grid = ElevationGrid::from_points_with(&cloud, &GridOptions::paper()).unwrap();
    Some(Heightfield::new(grid, Interpolation::Bicubic))
}

/// Plans paths for the metrics `names` on the paper's field, with Dijkstra or (with
/// `rrt = true`) RRT* at its defaults, under an optional slope limit, and drives them
/// (2 threads).
fn drive_paper_paths(
    field: &Heightfield,
    names: &[&str],
    rrt: bool,
    max_slope_deg: Option<f64>,
) -> Vec<(Vec<Point3<f64>>, SimResult)> {
    let (start, goal) = (Point2::new(START.0, START.1), Point2::new(GOAL.0, GOAL.1));
    let limits = Limits {
        max_slope_deg,
        ..Limits::none()
    };
    let plans: Vec<Vec<Point3<f64>>> = names
        .iter()
        .map(|n| {
            let metric = MetricKind::from_name(n, field, &limits).unwrap();
            let (found, path) = if rrt {
                let r = rrt_star(
                    field,
                    (start, goal),
                    &metric,
                    &limits,
                    &RrtStarConfig::default(),
                )
                .unwrap();
                (r.found, r.path)
            } else {
                let r = dijkstra(field, (start, goal), &metric, &limits).unwrap();
                (r.found, r.path)
            };
            assert!(found, "{n}");
            path
        })
        .collect();
    let sim = SimConfig {
        max_time: 200.0,
        ..SimConfig::default()
    };
    let runs = simulate_batch(field, &plans, &sim, Threads::new(2).unwrap());
    plans
        .into_iter()
        .zip(runs)
        .map(|(p, r)| (p, r.unwrap()))
        .collect()
}

#[test]
fn a_dijkstra_path_is_driven_to_the_goal_on_the_paper_field() {
    let Some(field) = paper_field() else { return };
    let runs = drive_paper_paths(&field, &["combined"], false, None);
    let (plan, run) = &runs[0];
    let (planned, driven) = planned_and_driven(plan, run, &field);
    println!(
        "{TABLE_HEADER}\n{}\n({:.0} simulated s per wall s)",
        table_row("dijkstra combined", run, &planned, &driven),
        run.real_time_factor()
    );
    assert_eq!(run.outcome, Outcome::GoalReached);
    assert!(run.cross_track.mean < 0.1, "{:?}", run.cross_track);
    assert!((driven.distance - planned.distance).abs() < 0.1 * planned.distance);
    // Rough ground: the chassis tilts, but it does not tip.
    assert!(run.max_tilt_deg > 10.0 && run.max_tilt_deg < 45.0);
}

/// The paper's Table 1, planned / driven, for the Dijkstra and RRT* paths of every metric,
/// without limits and with a 35 degree slope limit. Slow in a debug build (about 2000
/// simulated seconds): `cargo test --release --test sim -- --ignored --nocapture`.
#[test]
#[ignore]
fn paper_field_table_of_planned_and_driven_paths() {
    let Some(field) = paper_field() else { return };
    let names = ["distance", "height", "slope", "combined", "energy"];
    for max_slope in [None, Some(35.0)] {
        println!("\nslope limit: {max_slope:?} degrees\n{TABLE_HEADER}");
        for (planner, rrt) in [("dijkstra", false), ("rrt*", true)] {
            let runs = drive_paper_paths(&field, &names, rrt, max_slope);
            for (name, (plan, run)) in names.iter().zip(&runs) {
                let (planned, driven) = planned_and_driven(plan, run, &field);
                let label = format!("{planner} {name}");
                println!("{}", table_row(&label, run, &planned, &driven));
                assert!(!run.trajectory.is_empty());
            }
        }
    }
}

//! Cancellation: every long computation stops with a `Cancelled` error once its handle is
//! set, whether before it starts or from another thread while it runs, and runs unchanged
//! when the handle is never set.

use std::time::Duration;

use roughplan::planners::{
    Batch, Distance, Limits, PlanError, RrtStarConfig, SearchConfig, Slope, astar, astar_with,
    cost_to_come, cost_to_come_with, dijkstra, dijkstra_with, rrt_star, rrt_star_batch,
};
use roughplan::sim::{SimConfig, SimError, SimModel, simulate, simulate_batch};
use roughplan::terrain::nalgebra::{Point2, Point3};
use roughplan::terrain::{Cancel, Heightfield, Interpolation, SyntheticKind, Threads, synthetic};

fn hills(size: f64, resolution: f64) -> Heightfield {
    Heightfield::new(
        synthetic(SyntheticKind::Hills, [size, size], resolution, 1).unwrap(),
        Interpolation::Bicubic,
    )
}

fn cancelled() -> Cancel {
    let c = Cancel::new();
    c.cancel();
    c
}

/// Sets `cancel` from another thread after `delay`.
fn cancel_later(cancel: &Cancel, delay: Duration) -> std::thread::JoinHandle<()> {
    let c = cancel.clone();
    std::thread::spawn(move || {
        std::thread::sleep(delay);
        c.cancel();
    })
}

#[test]
fn grid_searches_stop_when_cancelled_and_are_unchanged_otherwise() {
    let field = hills(40.0, 0.2); // 201 x 201 nodes, more than one polling interval
    let (s, g) = (Point2::new(-19.0, -19.0), Point2::new(19.0, 18.0));
    let none = Limits::none();
    let live = SearchConfig {
        cancel: Some(Cancel::new()),
    };
    let d = dijkstra_with(&field, (s, g), &Distance, &none, &live).unwrap();
    let reference = dijkstra(&field, (s, g), &Distance, &none).unwrap();
    assert_eq!((d.path.clone(), d.cost), (reference.path, reference.cost));
    let a = astar_with(&field, (s, g), &Distance, &none, &live).unwrap();
    assert_eq!(
        a.cost,
        astar(&field, (s, g), &Distance, &none).unwrap().cost
    );
    let c = cost_to_come_with(&field, s, &Distance, &none, &live).unwrap();
    assert_eq!(
        c.costs(),
        cost_to_come(&field, s, &Distance, &none).unwrap().costs()
    );

    let stop = SearchConfig {
        cancel: Some(cancelled()),
    };
    assert_eq!(
        dijkstra_with(&field, (s, g), &Distance, &none, &stop),
        Err(PlanError::Cancelled)
    );
    assert_eq!(
        astar_with(&field, (s, g), &Slope::default(), &none, &stop),
        Err(PlanError::Cancelled)
    );
    assert_eq!(
        cost_to_come_with(&field, s, &Distance, &none, &stop).map(|_| ()),
        Err(PlanError::Cancelled)
    );
}

#[test]
fn a_long_search_is_stopped_from_another_thread() {
    let field = hills(200.0, 0.1); // 2001 x 2001 nodes: seconds of work
    let s = Point2::new(-99.0, -99.0);
    let config = SearchConfig {
        cancel: Some(Cancel::new()),
    };
    let t = cancel_later(config.cancel.as_ref().unwrap(), Duration::from_millis(100));
    let r = cost_to_come_with(&field, s, &Slope::default(), &Limits::none(), &config);
    t.join().unwrap();
    assert_eq!(r.map(|_| ()), Err(PlanError::Cancelled));
}

#[test]
fn rrt_star_and_its_batches_stop_when_cancelled() {
    let field = hills(40.0, 0.5);
    let (s, g) = (Point2::new(-18.0, -18.0), Point2::new(18.0, 18.0));
    let none = Limits::none();
    let plain = RrtStarConfig {
        iterations: 3000,
        seed: 5,
        ..Default::default()
    };
    let live = RrtStarConfig {
        cancel: Some(Cancel::new()),
        ..plain.clone()
    };
    let a = rrt_star(&field, (s, g), &Distance, &none, &plain).unwrap();
    let b = rrt_star(&field, (s, g), &Distance, &none, &live).unwrap();
    assert_eq!((a.path, a.cost, a.nodes), (b.path, b.cost, b.nodes));

    let stop = RrtStarConfig {
        cancel: Some(cancelled()),
        ..plain.clone()
    };
    assert_eq!(
        rrt_star(&field, (s, g), &Distance, &none, &stop).map(|_| ()),
        Err(PlanError::Cancelled)
    );
    assert_eq!(
        rrt_star_batch(
            &field,
            (s, g),
            &Distance,
            &none,
            &stop,
            &Batch::seeds([0, 1, 2]).with_threads(Threads::new(2).unwrap())
        )
        .map(|_| ()),
        Err(PlanError::Cancelled)
    );
    // 50 million iterations (hours), and a time budget of a minute: both stopped from outside.
    for config in [
        RrtStarConfig {
            iterations: 50_000_000,
            cancel: Some(Cancel::new()),
            ..plain.clone()
        },
        RrtStarConfig {
            iterations: 0,
            time_budget: Some(60.0),
            cancel: Some(Cancel::new()),
            ..plain.clone()
        },
    ] {
        let t = cancel_later(config.cancel.as_ref().unwrap(), Duration::from_millis(100));
        let r = rrt_star_batch(
            &field,
            (s, g),
            &Distance,
            &none,
            &config,
            &Batch::seeds([0, 1]).with_threads(Threads::new(2).unwrap()),
        );
        t.join().unwrap();
        assert_eq!(r.map(|_| ()), Err(PlanError::Cancelled));
    }
}

#[test]
fn simulations_and_their_batches_stop_when_cancelled() {
    let field = Heightfield::new(
        synthetic(SyntheticKind::Flat, [60.0, 60.0], 0.5, 0).unwrap(),
        Interpolation::Bicubic,
    );
    let snake: Vec<Point3<f64>> = (0..12)
        .flat_map(|i| {
            let y = 3.0 + 4.5 * i as f64;
            let (a, b) = if i % 2 == 0 { (3.0, 57.0) } else { (57.0, 3.0) };
            [Point3::new(a, y, 0.0), Point3::new(b, y, 0.0)]
        })
        .collect();
    for model in [SimModel::Physics, SimModel::Kinematic] {
        let stop = SimConfig {
            model,
            max_time: 100_000.0,
            cancel: Some(cancelled()),
            ..Default::default()
        };
        assert_eq!(
            simulate(&field, &snake, &stop).map(|_| ()),
            Err(SimError::Cancelled)
        );
        let two = Threads::new(2).unwrap();
        let runs = simulate_batch(&field, &[snake.clone(), snake.clone()], &stop, two);
        assert!(
            runs.iter()
                .all(|r| r.as_ref().err() == Some(&SimError::Cancelled))
        );
    }
    let config = SimConfig {
        max_time: 100_000.0,
        cancel: Some(Cancel::new()),
        ..Default::default()
    };
    let t = cancel_later(config.cancel.as_ref().unwrap(), Duration::from_millis(200));
    let r = simulate(&field, &snake, &config);
    t.join().unwrap();
    assert_eq!(r.map(|_| ()), Err(SimError::Cancelled));
    // Never set: the same run as without a handle.
    let short = vec![Point3::new(3.0, 3.0, 0.0), Point3::new(9.0, 3.0, 0.0)];
    let kinematic = SimConfig {
        model: SimModel::Kinematic,
        ..Default::default()
    };
    let a = simulate(&field, &short, &kinematic).unwrap();
    let b = simulate(
        &field,
        &short,
        &SimConfig {
            cancel: Some(Cancel::new()),
            ..kinematic.clone()
        },
    )
    .unwrap();
    assert_eq!(a.trajectory, b.trajectory);
}

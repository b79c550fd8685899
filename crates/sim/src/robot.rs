//! The six-wheeled skid-steer robot in a rapier world.
//!
//! Bodies: one dynamic chassis (a box of the chassis' size and mass) and six dynamic wheels
//! (rounded cylinders of the wheel's radius, width and mass, their axis along the chassis' y,
//! with the moment of inertia `wheel_inertia` about the axle). Each wheel hangs on an impulse
//! revolute joint about the chassis' y axis, anchored at the wheel's centre, with a velocity
//! motor (rapier's acceleration-based motor: the target speed is approached with gain
//! `motor_gain`, the torque capped at `max_wheel_torque`). The three wheels of a side get the
//! same target. The robot's parts collide with the terrain only.
//!
//! World: gravity 9.81 m/s² along −z, the time step `dt`, `solver_iterations` substeps of
//! rapier's soft-constraint solver, one Coulomb friction cone per contact point (rapier's
//! default "simplified" model adds a twist constraint per manifold that resists the wheels'
//! scrubbing and made the driven figures depend on the step size), joint warm-starting on (it
//! keeps the heavy chassis and the light wheels together), contact recycling off (wheels roll
//! over changing ground, their contacts must be recomputed every step).
//!
//! Why impulse joints, the wheel inertia, the motor gain and the solver iterations have the
//! values they have (each chosen by measurement) is in the repository's `docs/architecture.md`.

use nalgebra::{Matrix3, Point2, Vector3};
use rapier3d_f64::prelude::*;
use roughplan_terrain::Heightfield;

use crate::terrain::{ColliderGrid, ROBOT_GROUP, TERRAIN_GROUP};
use crate::{Command, RobotConfig, SimConfig, SimError};

/// Kinematic state of the chassis read from a plant.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChassisState {
    pub position: Vector3<f64>,
    /// Columns: the chassis' x, y and z axes in the world.
    pub rotation: Matrix3<f64>,
    /// Velocity along the chassis' x axis.
    pub forward_speed: f64,
    /// Angular velocity about the world's z.
    pub yaw_rate: f64,
}

/// The orientation that puts the chassis' z axis on the terrain's normal `n` and its x axis in
/// the tangent plane, heading `yaw` (its horizontal projection points along `yaw`).
pub(crate) fn terrain_frame(gradient: [f64; 2], yaw: f64) -> Matrix3<f64> {
    let n = Vector3::new(-gradient[0], -gradient[1], 1.0).normalize();
    let (s, c) = yaw.sin_cos();
    let x = Vector3::new(c, s, gradient[0] * c + gradient[1] * s).normalize();
    let y = n.cross(&x);
    Matrix3::from_columns(&[x, y, n])
}

/// A wheel's mass properties: its mass, `wheel_inertia` about the axle (local y) and, about the
/// other two axes, the solid cylinder's `m (3 r² + w²) / 12`, raised if needed to keep the
/// inertia tensor physical (each principal moment at most the sum of the other two).
fn wheel_mass_properties(robot: &RobotConfig) -> MassProperties {
    let (m, r, w) = (
        robot.wheel_mass,
        robot.robot.wheel_radius,
        robot.robot.wheel_width,
    );
    let axial = robot.wheel_inertia;
    let radial = (m * (3.0 * r * r + w * w) / 12.0).max(0.5 * axial);
    MassProperties::new(Vector::ZERO, m, Vector::new(radial, axial, radial))
}

fn to_glam(v: Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

pub(crate) struct PhysicsRobot {
    world: PhysicsWorld,
    chassis: RigidBodyHandle,
    joints: [ImpulseJointHandle; 6],
    targets: [f64; 6],
    gain: f64,
}

impl PhysicsRobot {
    /// Builds the world: the terrain collider and the robot standing at `start` heading `yaw`,
    /// laid on the terrain's tangent plane and lifted so no wheel starts inside the ground.
    pub fn new(
        field: &Heightfield,
        start: Point2<f64>,
        yaw: f64,
        robot: &RobotConfig,
        sim: &SimConfig,
    ) -> Result<Self, SimError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        let ip = &mut world.integration_parameters;
        ip.dt = sim.dt;
        ip.num_solver_iterations = sim.solver_iterations;
        ip.warmstart_joints = true;
        ip.contact_recycling = false;
        ip.friction_model = FrictionModel::Coulomb;

        let grid = ColliderGrid::new(field, sim.terrain_subdivision)?;
        world.colliders.insert(grid.collider());

        let sample = field.try_sample(start)?;
        let rot = terrain_frame([sample.gradient.x, sample.gradient.y], yaw);
        let ground = Vector3::new(start.x, start.y, sample.height);
        let mut centre = ground + rot.column(2) * robot.chassis_centre_height();
        let offsets = robot
            .wheel_positions()
            .map(|w| Vector3::new(w[0], w[1], w[2]));
        // Lift so that every wheel centre is at least a wheel radius (measured along the local
        // normal) above the terrain under it.
        let mut lift: f64 = 0.0;
        for o in &offsets {
            let w = centre + rot * o;
            if let Some(s) = field.sample(Point2::new(w.x, w.y)) {
                let nz = s.normal().z;
                lift = lift.max(s.height + robot.robot.wheel_radius / nz - w.z);
            }
        }
        centre.z += lift + 0.005;
        let q = Rotation::from_mat3(&Mat3::from_cols(
            to_glam(rot.column(0).into()),
            to_glam(rot.column(1).into()),
            to_glam(rot.column(2).into()),
        ))
        .normalize();
        let groups = InteractionGroups::new(ROBOT_GROUP, TERRAIN_GROUP, InteractionTestMode::And);

        let chassis_body = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(to_glam(centre), q))
            .can_sleep(false)
            .build();
        let chassis_collider = ColliderBuilder::cuboid(
            0.5 * robot.robot.chassis_length,
            0.5 * robot.robot.chassis_width,
            0.5 * robot.robot.chassis_height,
        )
        .mass(robot.chassis_mass())
        .friction(robot.chassis_friction)
        .friction_combine_rule(CoefficientCombineRule::Max)
        .restitution(0.0)
        .collision_groups(groups)
        .build();
        let (chassis, _) = world.insert(chassis_body, chassis_collider);

        let border = (0.02f64)
            .min(0.25 * robot.robot.wheel_width)
            .min(0.2 * robot.robot.wheel_radius);
        let gain = robot.motor_gain;
        let mut joints = Vec::with_capacity(6);
        for o in &offsets {
            let w = centre + rot * o;
            let body = RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(to_glam(w), q))
                .can_sleep(false)
                .build();
            // parry's cylinders are along their local y: the axle.
            let collider = ColliderBuilder::round_cylinder(
                0.5 * robot.robot.wheel_width - border,
                robot.robot.wheel_radius - border,
                border,
            )
            .mass_properties(wheel_mass_properties(robot))
            .friction(robot.wheel_friction)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .restitution(0.0)
            .collision_groups(groups)
            .build();
            let (wheel, _) = world.insert(body, collider);
            let joint = RevoluteJointBuilder::new(Vector::Y)
                .local_anchor1(to_glam(*o))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false)
                .motor_velocity(0.0, gain)
                .motor_max_force(robot.max_wheel_torque);
            joints.push(world.insert_impulse_joint(chassis, wheel, joint));
        }
        let joints = [
            joints[0], joints[1], joints[2], joints[3], joints[4], joints[5],
        ];
        Ok(PhysicsRobot {
            world,
            chassis,
            joints,
            targets: [0.0; 6],
            gain,
        })
    }

    /// Sets the wheel motors' targets (left wheels are joints 0..3, right 3..6).
    pub fn apply(&mut self, cmd: &Command) {
        for i in 0..6 {
            let target = if i < 3 { cmd.left } else { cmd.right };
            if target == self.targets[i] {
                continue;
            }
            self.targets[i] = target;
            if let Some(j) = self.world.impulse_joints.get_mut(self.joints[i], true) {
                j.data
                    .set_motor_velocity(JointAxis::AngX, target, self.gain);
            }
        }
    }

    /// Advances the world by one step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// The chassis' state, `None` when it is not finite.
    pub fn state(&self) -> Option<ChassisState> {
        let b = &self.world.bodies[self.chassis];
        let t = b.translation();
        let m = Mat3::from_quat(*b.rotation());
        let col = |c: Vector| Vector3::new(c.x, c.y, c.z);
        let rotation = Matrix3::from_columns(&[col(m.x_axis), col(m.y_axis), col(m.z_axis)]);
        let lv = b.linvel();
        let av = b.angvel();
        let forward_speed = rotation.column(0).dot(&Vector3::new(lv.x, lv.y, lv.z));
        let state = ChassisState {
            position: Vector3::new(t.x, t.y, t.z),
            rotation,
            forward_speed,
            yaw_rate: av.z,
        };
        let finite = state.position.iter().all(|v| v.is_finite())
            && state.rotation.iter().all(|v| v.is_finite())
            && forward_speed.is_finite()
            && av.z.is_finite();
        finite.then_some(state)
    }

    /// Worst distance between a wheel's centre and its joint anchor on the chassis, metres
    /// (the joints' drift; should stay ≪ the wheel radius).
    #[cfg(test)]
    pub fn joint_error(&self, robot: &RobotConfig) -> f64 {
        let c = &self.world.bodies[self.chassis];
        let offsets = robot.wheel_positions();
        let mut worst: f64 = 0.0;
        for (i, &h) in self.joints.iter().enumerate() {
            let Some(j) = self.world.impulse_joints.get(h) else {
                return f64::INFINITY;
            };
            let w = self.world.bodies[j.body2()].translation();
            let o = offsets[i];
            let anchor = c.position().transform_point(Vector::new(o[0], o[1], o[2]));
            worst = worst.max((w - anchor).length());
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roughplan_terrain::{Interpolation, SyntheticKind, synthetic};

    fn flat() -> Heightfield {
        let grid = synthetic(SyntheticKind::Flat, [10.0, 10.0], 0.25, 0).unwrap();
        Heightfield::new(grid, Interpolation::Bilinear)
    }

    /// Runs `steps` steps with wheel speeds `(left, right)` after a 1 s settle; returns the
    /// final state and the worst joint drift seen.
    fn drive(left: f64, right: f64, steps: usize, yaw: f64) -> (ChassisState, f64, ChassisState) {
        let robot = RobotConfig::default();
        let sim = SimConfig::default();
        let mut r = PhysicsRobot::new(&flat(), Point2::new(5.0, 5.0), yaw, &robot, &sim).unwrap();
        for _ in 0..120 {
            r.step();
        }
        let start = r.state().unwrap();
        r.apply(&Command {
            v: 0.0,
            omega: 0.0,
            left,
            right,
        });
        let mut drift: f64 = r.joint_error(&robot);
        for _ in 0..steps {
            r.step();
            drift = drift.max(r.joint_error(&robot));
        }
        (start, drift, r.state().unwrap())
    }

    #[test]
    fn robot_rests_level_at_its_clearance() {
        let (start, drift, end) = drive(0.0, 0.0, 1200, 0.7);
        let robot = RobotConfig::default();
        // Centre height: clearance + half the chassis height, minus a hair of contact
        // penetration.
        assert!(
            (start.position.z - robot.chassis_centre_height()).abs() < 0.01,
            "{}",
            start.position.z
        );
        assert!(start.rotation[(2, 2)] > 0.9999);
        // Parked for 10 s, wheels braked: the solver's creep stays below a centimetre.
        let creep = (end.position - start.position).norm();
        assert!(creep < 0.01, "crept {creep} m");
        assert!(drift < 1e-3, "joint drift {drift}");
        let (_, _, yaw) = crate::simulate::roll_pitch_yaw(&start.rotation);
        assert!((yaw - 0.7).abs() < 1e-3);
    }

    #[test]
    fn positive_wheel_speeds_drive_forward_at_the_rolling_speed() {
        let w = 2.0;
        let (start, drift, end) = drive(w, w, 360, 0.3);
        let dir = Vector3::new(0.3f64.cos(), 0.3f64.sin(), 0.0);
        let moved = end.position - start.position;
        // 3 s at w r = 0.3 m/s, minus the spin-up.
        assert!(
            moved.dot(&dir) > 0.8 && moved.dot(&dir) < 0.9 + 1e-9,
            "{moved}"
        );
        assert!(
            (end.forward_speed - w * 0.15).abs() < 0.01,
            "{}",
            end.forward_speed
        );
        assert!(moved.cross(&dir).norm() < 0.01);
        assert!(drift < 1e-3, "joint drift {drift}");
    }

    #[test]
    fn opposite_wheel_speeds_turn_on_the_spot_with_skid() {
        let w = 4.0;
        let (start, drift, end) = drive(-w, w, 360, 0.0);
        let ideal = 2.0 * w * 0.15 / 0.44;
        // Counter-clockwise, slower than the ideal differential drive (the wheels scrub
        // sideways), on the spot.
        assert!(
            end.yaw_rate > 0.2 * ideal && end.yaw_rate < 0.8 * ideal,
            "{} vs {ideal}",
            end.yaw_rate
        );
        assert!((end.position - start.position).xy().norm() < 0.05);
        assert!(drift < 1e-3, "joint drift {drift}");
    }
}

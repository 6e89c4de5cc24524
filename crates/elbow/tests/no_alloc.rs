//! Hot paths allocate nothing: a counting global allocator watches this thread while every
//! hot operation runs, including a whole simulation with a wall and a controller.
#![allow(unsafe_code, clippy::unwrap_used)]

use elbow::control::{
    CartesianStiffness, ComputedTorque, Controller, ForceControl, Passive, Reference,
};
use elbow::sim::{Recorder, Sample};
use elbow::trajectory::{CartesianPath, CartesianTrajectory};
use elbow::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialised, no destructor: safe to touch from inside the allocator.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: defers every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as our caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as our caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations_in(what: &str, f: impl FnOnce()) {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    let n = ALLOCATIONS.with(Cell::get) - before;
    assert_eq!(n, 0, "{what} allocated {n} times");
}

struct Discard(f64);
impl Recorder for Discard {
    fn record(&mut self, s: &Sample) {
        self.0 += s.energy;
    }
}

#[test]
fn hot_paths_allocate_nothing() {
    // Everything that may allocate is built first.
    let arm = Arm::spong_acrobot().with_friction([0.1, 0.1]).unwrap();
    let wall = Wall::new([1.5, 0.0], [-1.0, 0.0], 1e5, 200.0, 0.3).unwrap();
    let path = CartesianPath::Circle {
        center: [1.5, 1.0],
        radius: 0.4,
        period: 2.0,
        phase: 0.0,
    };
    let traj = CartesianTrajectory::new(&arm, path, ElbowBranch::Up).unwrap();
    let mut tracking =
        ComputedTorque::new([100.0, 100.0], [20.0, 20.0], Reference::Cartesian(traj)).unwrap();
    let mut force = ForceControl::new([10.0, 0.0], Mat2::diag(20.0, 20.0), 2.0, true).unwrap();
    let mut spring = CartesianStiffness::new(
        Mat2::diag(50.0, 50.0),
        Mat2::diag(5.0, 5.0),
        [1.4, 0.5],
        true,
    )
    .unwrap();
    let dp = Integrator::dormand_prince(1e-9, 1e-11).unwrap();
    let x = State::new([0.4, 0.9], [0.3, -0.2]);
    let mut batch = batch::Batch::zeros(256);
    let (t1, t2) = (vec![0.1; 256], vec![0.2; 256]);
    let (mut o1, mut o2) = (vec![0.0; 256], vec![0.0; 256]);
    let mut sink = 0.0;

    allocations_in("kinematics", || {
        let p = kinematics::tip_position(&arm, x.q);
        sink +=
            kinematics::jacobian(&arm, x.q).det() + kinematics::jacobian_dot(&arm, x.q, x.qd).det();
        sink += ik(&arm, p, ElbowBranch::Down).unwrap()[0] + ik_near(&arm, p, x.q).unwrap().q[1];
        sink += kinematics::velocity_ik(&arm, x.q, [0.1, 0.2]).unwrap()[0];
        sink += kinematics::velocity_ik_damped(&arm, x.q, [0.1, 0.2], 0.1, 0.2).unwrap()[0];
        sink += kinematics::condition_number(&arm, x.q);
        // The error paths too: an unreachable target is reported without a heap string.
        sink += ik(&arm, [9.0, 0.0], ElbowBranch::Up).is_err() as u8 as f64;
    });
    allocations_in("statics and dynamics", || {
        sink += statics::joint_torques(&arm, x.q, [1.0, 2.0], true).unwrap()[0];
        sink += statics::tip_force(&arm, x.q, [1.0, 2.0], true).unwrap()[1];
        sink += dynamics::mass_matrix(&arm, x.q).det() + dynamics::coriolis(&arm, x.q, x.qd)[0];
        sink += dynamics::forward_dynamics(&arm, x.q, x.qd, [1.0, 0.5]).unwrap()[0];
        sink += dynamics::inverse_dynamics(&arm, x.q, x.qd, [1.0, 0.5]).unwrap()[1];
        sink += dynamics::energy(&arm, x.q, x.qd).total;
        sink += dynamics::operational_space_inertia(&arm, x.q)
            .unwrap()
            .det();
        sink += statespace::linearize(&arm, &x, [0.0, 0.0]).unwrap().a[2][0];
    });
    allocations_in("integrators", || {
        for integrator in [
            Integrator::Euler,
            Integrator::SemiImplicitEuler,
            Integrator::Rk4,
            dp,
        ] {
            let mut h = 1e-3;
            sink += integrator
                .advance(&arm, |_, _: &State| Ok([0.5, 0.1]), 0.0, &x, 1e-3, &mut h)
                .unwrap()
                .q[0];
        }
    });
    allocations_in("controllers", || {
        let contact = wall.contact_force([1.501, 0.3], [0.0, 0.1]);
        for c in [&tracking as &dyn Controller, &force, &spring] {
            sink += c.torque(&arm, 0.3, &x, contact).unwrap()[0];
        }
        tracking.update(&arm, 0.3, &x, contact, 1e-3).unwrap();
        force.update(&arm, 0.3, &x, contact, 1e-3).unwrap();
    });
    allocations_in("batch", || {
        batch::forward_dynamics(&arm, &batch, &t1, &t2, &mut o1, &mut o2).unwrap();
        batch::step_rk4(&arm, &mut batch, &t1, &t2, 1e-3).unwrap();
    });
    // Simulations: built (boxing the controller and the wall) outside, stepped inside.
    let q0 = kinematics::ik(&arm, [1.3, 0.5], ElbowBranch::Up).unwrap();
    let cfg = SimConfig {
        duration: 1.0,
        ..SimConfig::default()
    };
    fn setup<'a>(
        arm: &Arm,
        wall: Wall,
        q0: Vec2,
        controller: Box<dyn Controller + Send + 'a>,
        config: SimConfig,
    ) -> SimSetup<'a> {
        SimSetup {
            arm: arm.clone(),
            config,
            controller,
            environments: vec![Box::new(wall)],
            initial: State::new(q0, [0.0, 0.0]),
        }
    }
    let mut continuous =
        Simulation::new(setup(&arm, wall, q0, Box::new(&mut spring), cfg)).unwrap();
    let sampled_cfg = SimConfig {
        control_period: Some(0.01),
        ..cfg
    };
    let mut sampled =
        Simulation::new(setup(&arm, wall, q0, Box::new(&mut force), sampled_cfg)).unwrap();
    let mut stepped = Simulation::new(setup(&arm, wall, q0, Box::new(Passive), cfg)).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    allocations_in("a whole simulation", || {
        let mut rec = Discard(0.0);
        let mut progress = |f: f64| sink += f;
        let r = continuous.run(
            &mut rec,
            RunOptions {
                progress: Some(&mut progress),
                stop: Some(&stop),
            },
        );
        sink += r.summary.last.energy + rec.0;
        let r = sampled.run(&mut rec, RunOptions::default());
        sink += r.summary.last.energy;
        stepped.apply_tip_force([1.0, -2.0]).unwrap();
        stepped.step();
        stepped.run_until(0.5);
        sink += stepped.sample().energy + stepped.summary().last.t;
    });
    assert!(sink.is_finite());
    // And the counter does count.
    let before = ALLOCATIONS.with(Cell::get);
    let v: Vec<u8> = Vec::with_capacity(10);
    assert!(ALLOCATIONS.with(Cell::get) > before && v.capacity() >= 10);
}

#[test]
fn sysid_regressor_and_row_folding_allocate_nothing() {
    use elbow::sysid::lsq::{Triangle, P};
    use elbow::sysid::{regressor, Known};
    let known = Known {
        l1: 0.2,
        gravity: 9.81,
        gear: [6.0, -6.0],
        coulomb_speed: 0.01,
        coulomb_time: 0.0,
    };
    let mut t = Triangle::new(P);
    allocations_in("sysid regressor and Givens folding", || {
        for i in 0..100 {
            let x = i as f64 * 0.1;
            let y = regressor(&known, [x.sin(), x.cos()], [x, -x], [1.0 - x, x]);
            t.add_row(&y[0], 0.3);
            t.add_row(&y[1], -0.2);
        }
    });
    assert_eq!(t.rows, 200);
}

#[test]
fn step_derivatives_allocate_nothing() {
    // The exact Jacobians of one step (docs/derivation.md §13), for every fixed-step method,
    // on an arm with friction.
    let arm = Arm::spong_acrobot().with_friction([0.1, 0.1]).unwrap();
    let x = State::new([0.4, 0.9], [0.3, -0.2]);
    let mut sink = 0.0;
    allocations_in("derivatives::step", || {
        for integ in [
            Integrator::Rk4,
            Integrator::Euler,
            Integrator::SemiImplicitEuler,
        ] {
            let (next, j) = elbow::derivatives::step(&arm, integ, &x, [0.0, 0.5], 0.002).unwrap();
            sink += next.q[0] + j.a[3][1] + j.b[2][1];
        }
        let (xdot, j) = elbow::derivatives::dynamics(&arm, &x, [0.0, 0.5]);
        sink += xdot[3] + j.a[2][0];
    });
    assert!(sink.is_finite());
}

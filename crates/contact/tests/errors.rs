//! Every documented refusal of bad input, with the parameter it names.

use entrain_contact::params::{self, Elastic};
use entrain_contact::{
    Body, ContactError, EpsdRolling, HertzDamping, HertzNormal, Kinematics, LawSpec, LinearDamping,
    LinearNormal, LinearTangential, MindlinTangential, NormalSpec, Plane, RollingSpec, Sliding,
    TangentialSpec, Tension,
};
use glam::DVec3;

fn names(result: Result<impl std::fmt::Debug, ContactError>, parameter: &str) {
    match result {
        Err(ContactError::OutOfRange { parameter: p, .. })
        | Err(ContactError::BadVector { parameter: p, .. }) => {
            assert_eq!(p, parameter)
        }
        other => panic!("expected an error naming {parameter}, got {other:?}"),
    }
}

#[test]
fn bad_law_parameters_are_refused_with_their_name_and_range() {
    for k in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        names(
            LinearNormal::new(k, 0.5, Tension::Allowed),
            "normal stiffness",
        );
        names(LinearTangential::new(k, 0.5, 0.5, true), "shear stiffness");
    }
    names(
        LinearNormal::new(1e8, -0.1, Tension::Allowed),
        "normal damping ratio",
    );
    names(
        LinearNormal::new(1e8, f64::NAN, Tension::Allowed),
        "normal damping ratio",
    );
    names(
        LinearTangential::new(1e8, -0.5, 0.0, true),
        "friction coefficient",
    );
    names(
        LinearTangential::new(1e8, f64::NAN, 0.0, true),
        "friction coefficient",
    );
    names(
        LinearTangential::new(1e8, 0.5, -1.0, true),
        "tangential damping ratio",
    );
    names(
        MindlinTangential::new(1e9, -0.1, 0.0, true),
        "friction coefficient",
    );
    names(
        MindlinTangential::new(0.0, 0.1, 0.0, true),
        "effective shear modulus",
    );
    for e in [0.0, -0.2, 1.5, f64::NAN] {
        names(
            LinearNormal::with_damping(1e8, LinearDamping::Restitution(e), Tension::Allowed),
            "restitution",
        );
    }
    // With the cut-off a linear contact cannot go below exp(−2) with β < 1.
    names(
        LinearNormal::with_damping(1e8, LinearDamping::Restitution(0.1), Tension::CutOff),
        "restitution",
    );
    names(
        HertzNormal::new(-1.0, HertzDamping::Restitution(0.5), Tension::Allowed),
        "effective modulus",
    );
    names(
        HertzNormal::new(1e9, HertzDamping::Restitution(0.01), Tension::CutOff),
        "restitution",
    );
    names(
        HertzNormal::new(1e9, HertzDamping::Coefficient(-1.0), Tension::Allowed),
        "Hertz damping coefficient",
    );
    names(
        EpsdRolling::new(-0.1, 2.25, 0.0),
        "rolling friction coefficient",
    );
    names(EpsdRolling::new(0.1, 0.0, 0.0), "rolling stiffness factor");
    names(EpsdRolling::new(0.1, 2.25, -1.0), "rolling damping ratio");
    names(Elastic::new(0.0, 0.3), "youngs_modulus");
    names(Elastic::new(1e9, 0.5), "poisson_ratio");
    names(Elastic::new(1e9, -1.0), "poisson_ratio");
    names(
        params::linear_restitution(1.0, Tension::Allowed),
        "damping ratio",
    );
    names(
        params::linear_contact_time(1e8, 0.5, 0.0, Tension::Allowed),
        "contact mass",
    );
    names(
        params::linear_from_contact_time(-1.0, 0.5, 1.0, Tension::Allowed),
        "contact time",
    );
    names(params::critical_dt_undamped(1e8, -1.0), "mass");
    names(params::critical_dt_damped(1e8, 1.0, -0.5), "damping ratio");
    names(params::hertz_impact(1e9, 0.01, 1.0, 0.0), "impact speed");
    names(
        params::rayleigh_time(
            0.0,
            2500.0,
            Elastic {
                youngs_modulus: 1e9,
                poisson_ratio: 0.3,
            },
        ),
        "radius",
    );
}

#[test]
fn bad_bodies_and_pairs_are_refused() {
    names(
        Body::mobile(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 0.0, 1.0),
        "radius",
    );
    names(
        Body::mobile(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 1.0, 0.0),
        "mass",
    );
    names(
        Body::mobile(DVec3::NAN, DVec3::ZERO, DVec3::ZERO, 1.0, 1.0),
        "position",
    );
    names(
        Body::mobile(DVec3::ZERO, DVec3::INFINITY, DVec3::ZERO, 1.0, 1.0),
        "velocity",
    );
    names(
        Body::mobile(DVec3::ZERO, DVec3::ZERO, DVec3::NAN, 1.0, 1.0),
        "angular_velocity",
    );
    names(Body::fixed(DVec3::ZERO, -1.0), "radius");
    names(Plane::new(DVec3::ZERO, DVec3::ZERO), "normal");
    names(Plane::new(DVec3::ZERO, DVec3::NAN), "normal");
    let fixed = Body::fixed(DVec3::ZERO, 1.0).unwrap();
    let other = Body::fixed(DVec3::X, 1.0).unwrap();
    assert_eq!(
        Kinematics::sphere_sphere(&fixed, &other),
        Err(ContactError::BothFixed)
    );
    let plane = Plane::new(DVec3::ZERO, DVec3::Z).unwrap();
    assert_eq!(
        Kinematics::sphere_plane(&fixed, &plane),
        Err(ContactError::BothFixed)
    );
    let a = Body::mobile(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, 1.0, 1.0).unwrap();
    assert_eq!(
        Kinematics::sphere_sphere(&a, &fixed),
        Err(ContactError::CoincidentCentres)
    );
    // A body with NaN written into its fields gives no contact, never a NaN force.
    let mut broken = a;
    broken.position = DVec3::NAN;
    assert_eq!(Kinematics::sphere_sphere(&broken, &other), Ok(None));
    assert!(broken.validate().is_err());
}

#[test]
fn unknown_law_combinations_are_refused_at_load_time() {
    let linear = NormalSpec::Linear {
        stiffness: 1e8,
        damping: LinearDamping::CriticalRatio(0.5),
        tension: Tension::Allowed,
        fixed_partner_mass: Default::default(),
    };
    let spec = LawSpec {
        normal: linear,
        tangential: TangentialSpec::Mindlin {
            friction: 0.5,
            damping_ratio: 0.0,
            dashpot_while_sliding: true,
            sliding: None,
            cap_normal: Default::default(),
        },
        rolling: RollingSpec::None,
    };
    let err = spec.validate().unwrap_err();
    assert!(matches!(
        err,
        ContactError::UnsupportedCombination {
            normal: "linear",
            tangential: "mindlin",
            ..
        }
    ));
    assert!(err.to_string().contains("linear+linear+none"), "{err}");
    let spec = LawSpec {
        normal: linear,
        tangential: TangentialSpec::None,
        rolling: RollingSpec::Epsd {
            coefficient: 0.1,
            stiffness_factor: 2.25,
            damping_ratio: 0.0,
        },
    };
    assert!(matches!(
        spec.validate(),
        Err(ContactError::UnsupportedCombination { .. })
    ));
    let spec = LawSpec {
        normal: linear,
        tangential: TangentialSpec::Linear {
            stiffness: 1e8,
            friction: -1.0,
            damping_ratio: 0.5,
            dashpot_while_sliding: true,
            sliding: None,
            cap_normal: Default::default(),
            fixed_partner_mass: Default::default(),
        },
        rolling: RollingSpec::None,
    };
    names(spec.validate(), "friction coefficient");
    // The older flag and the convention contradict each other.
    let spec = LawSpec {
        normal: linear,
        tangential: TangentialSpec::Linear {
            stiffness: 1e8,
            friction: 0.5,
            damping_ratio: 0.5,
            dashpot_while_sliding: false,
            sliding: Some(Sliding::CapSum),
            cap_normal: Default::default(),
            fixed_partner_mass: Default::default(),
        },
        rolling: RollingSpec::None,
    };
    names(spec.validate(), "dashpot_while_sliding");
}

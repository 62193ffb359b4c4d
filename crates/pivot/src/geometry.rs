//! The pocket and the rolling motion out of it: which supports the grain pivots over, the rolling
//! axis, θ0, the path radius R, the contact-axis distance L and the modified mass (physics notes §1).
//!
//! Frame: `up` is against gravity, `downstream` is the direction the centre starts to move in the
//! plane normal to the axis, and θ is the angle of the lever arm (axis → centre) from the
//! downstream horizontal, measured upwards: the grain starts at θ0 upstream of the axis, passes
//! the crest, and lands in the next pocket on the far side.

use std::f64::consts::PI;

use glam::{DMat3, DVec3};

use crate::error::{PivotError, Result, direction, finite_vec, non_negative, positive};

/// A sphere: centre (m) and radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sphere {
    /// Centre (m).
    pub center: DVec3,
    /// Radius (m), > 0.
    pub radius: f64,
}

impl Sphere {
    /// A checked sphere.
    pub fn new(center: DVec3, radius: f64) -> Result<Self> {
        Ok(Self {
            center: finite_vec("center", center)?,
            radius: positive("radius", radius)?,
        })
    }
}

/// How the grain's inertia enters the motion along the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MassModel {
    /// Rolling without slip on the supports: m_mod = m (1 + (2/5) (r/L)²) (physics notes §1).
    #[default]
    Rolling,
    /// Sliding without spin: m_mod = m.
    Sliding,
}

/// The physical setting of a pocket: what pushes, what pulls, what the grain is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Setting {
    /// Direction of the applied force (normalised; usually horizontal, the flow direction).
    pub flow: DVec3,
    /// Gravitational acceleration (m/s²), e.g. (0, 0, −9.81); tilt it for a sloping bed.
    pub gravity: DVec3,
    /// Grain density (kg/m³).
    pub density: f64,
    /// Inertia model along the path.
    pub mass_model: MassModel,
    /// Largest |gap| between the grain and a support accepted as touching, relative to the sum of
    /// their radii.
    pub contact_tolerance: f64,
}

impl Setting {
    /// Horizontal flow at `angle` (rad from +x), standard gravity (9.81 m/s² along −z), rolling.
    pub fn horizontal(angle: f64, density: f64) -> Result<Self> {
        if !angle.is_finite() {
            return Err(PivotError::OutOfRange {
                parameter: "flow angle",
                value: angle,
                valid: "finite",
            });
        }
        Ok(Self {
            flow: DVec3::new(angle.cos(), angle.sin(), 0.0),
            gravity: DVec3::new(0.0, 0.0, -9.81),
            density: positive("density", density)?,
            mass_model: MassModel::Rolling,
            contact_tolerance: 1e-9,
        })
    }

    /// The same setting on a bed sloping down by `slope` (rad) towards the flow direction: gravity
    /// gains a component along the flow.
    pub fn with_slope(mut self, slope: f64) -> Result<Self> {
        if !(slope.is_finite() && slope.abs() < PI / 2.0) {
            return Err(PivotError::OutOfRange {
                parameter: "slope",
                value: slope,
                valid: "finite and in (-pi/2, pi/2)",
            });
        }
        let g = self.gravity.length();
        let flow = DVec3::new(self.flow.x, self.flow.y, 0.0).normalize_or_zero();
        self.gravity = g * (slope.sin() * flow - slope.cos() * DVec3::Z);
        Ok(self)
    }

    /// The same setting with another inertia model.
    pub fn with_mass_model(mut self, mass_model: MassModel) -> Self {
        self.mass_model = mass_model;
        self
    }

    fn validate(&self) -> Result<(DVec3, DVec3)> {
        let flow = direction("flow", self.flow)?;
        let g_dir = direction("gravity", self.gravity)?;
        positive("density", self.density)?;
        non_negative("contact_tolerance", self.contact_tolerance)?;
        Ok((flow, g_dir))
    }
}

/// A grain resting on three supports.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pocket {
    /// The mobile grain.
    pub grain: Sphere,
    /// The three spheres it rests on.
    pub supports: [Sphere; 3],
}

impl Pocket {
    /// The paper's pocket: a grain of diameter `d1` resting on three mutually touching spheres of
    /// diameter `d2` whose centres form an equilateral triangle at z = 0, one edge normal to +x on
    /// the downstream (+x) side.
    pub fn tetrahedral(d1: f64, d2: f64) -> Result<Self> {
        let (r1, r2) = (positive("d1", d1)? / 2.0, positive("d2", d2)? / 2.0);
        // Triangle of side d2 with circumradius d2/√3; the downstream edge at x = d2/(2√3).
        let c = d2 / 3.0_f64.sqrt();
        let supports = [
            Sphere::new(DVec3::new(-c, 0.0, 0.0), r2)?,
            Sphere::new(DVec3::new(0.5 * c, 0.5 * d2, 0.0), r2)?,
            Sphere::new(DVec3::new(0.5 * c, -0.5 * d2, 0.0), r2)?,
        ];
        let reach = r1 + r2;
        let height = reach * reach - c * c;
        if height <= 0.0 {
            return Err(PivotError::Degenerate {
                what: "the grain is too small for the triangle: it falls through",
            });
        }
        Ok(Self {
            grain: Sphere::new(DVec3::new(0.0, 0.0, height.sqrt()), r1)?,
            supports,
        })
    }
}

/// What the grain pivots over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Pivoting {
    /// Rolls over two supports (indices into `Pocket::supports`), losing the third.
    Pair(usize, usize),
    /// Rolls over one support, losing the other two (the flow points at it).
    Single(usize),
}

/// The rolling motion out of a pocket: everything the closed form and the exact model need.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pivot {
    /// Which supports carry the grain while it rolls.
    pub pivoting: Pivoting,
    /// Foot of the perpendicular from the grain centre on the rolling axis (m).
    pub axis_point: DVec3,
    /// Unit vector along the rolling axis.
    pub axis: DVec3,
    /// Unit vector in the rolling plane, horizontal-most, pointing downstream.
    pub downstream: DVec3,
    /// Unit vector in the rolling plane against gravity.
    pub up: DVec3,
    /// Pivot angle θ0 (rad).
    pub theta0: f64,
    /// Radius of the centre's path about the axis, R (m).
    pub path_radius: f64,
    /// Distance from the grain centre to the instantaneous axis through the contact points, L (m).
    pub contact_axis_distance: f64,
    /// Grain diameter d (m).
    pub diameter: f64,
    /// Grain mass m (kg).
    pub mass: f64,
    /// Modified mass m_mod (kg).
    pub modified_mass: f64,
    /// Weight W = m |g| (N).
    pub weight: f64,
    /// |g| (m/s²).
    pub gravity: f64,
    /// Components of the unit force direction along (downstream, up).
    pub force_components: (f64, f64),
    /// Components of the unit gravity direction along (downstream, up).
    pub gravity_components: (f64, f64),
    /// Angle of the crest, where the potential is largest (π/2 on a level bed).
    pub theta_crest: f64,
    /// Angle at which the centre reaches the mirror of its start: the next pocket (π − θ0 level).
    pub theta_landing: f64,
    /// Mean cosine between the pivot contacts' normals and the lever, R/(r1 + r2) for a pair
    /// (1 for a single support): converts radial support into the sum of contact normal forces.
    pub contact_cosine: f64,
}

/// The general tangential force along the path: F (a_f sin θ + b_f cos θ) + W (a_g sin θ + b_g cos θ).
#[inline]
fn tangential(c: (f64, f64), theta: f64) -> f64 {
    c.0 * theta.sin() + c.1 * theta.cos()
}

impl Pivot {
    /// Finds how the grain leaves `pocket` under a force along `setting.flow`: by statics of the
    /// three normal support forces, the first support to unload is lost and the grain rolls over
    /// the other two; when two unload together it rolls over the third alone.
    pub fn from_pocket(pocket: &Pocket, setting: &Setting) -> Result<Self> {
        let (flow, g_dir) = setting.validate()?;
        let grain = Sphere::new(pocket.grain.center, pocket.grain.radius)?;
        let mut normals = [DVec3::ZERO; 3];
        for (m, s) in pocket.supports.iter().enumerate() {
            Sphere::new(s.center, s.radius)?;
            let reach = grain.radius + s.radius;
            let d = grain.center - s.center;
            let gap = d.length() - reach;
            let tolerance = setting.contact_tolerance * reach;
            if gap.is_nan() || gap.abs() > tolerance {
                return Err(PivotError::NotTouching {
                    support: m,
                    gap,
                    tolerance,
                });
            }
            normals[m] = d / d.length();
        }
        let a = DMat3::from_cols(normals[0], normals[1], normals[2]);
        if a.determinant().abs() < 1e-9 {
            return Err(PivotError::Degenerate {
                what: "the grain centre and its three contacts are coplanar",
            });
        }
        let inv = a.inverse();
        let mass = setting.density * 4.0 / 3.0 * PI * grain.radius.powi(3);
        let weight = mass * setting.gravity.length();
        // Σ N_m n_m + W ĝ + F f̂ = 0, so N = N0 + F N1.
        let n0 = -(inv * (weight * g_dir));
        let n1 = -(inv * flow);
        for m in 0..3 {
            if n0[m] < -1e-9 * weight {
                return Err(PivotError::Unstable {
                    support: m,
                    force: n0[m],
                });
            }
        }
        // The force at which each support unloads, for those the force unloads at all.
        let mut unload: Vec<(f64, usize)> = (0..3)
            .filter(|&m| n1[m] < 0.0)
            .map(|m| (n0[m].max(0.0) / -n1[m], m))
            .collect();
        if unload.is_empty() {
            return Err(PivotError::CannotDislodge {
                flow: flow.to_array(),
            });
        }
        unload.sort_by(|x, y| x.0.total_cmp(&y.0));
        let lost = unload[0].1;
        let tie =
            unload.len() > 1 && (unload[1].0 - unload[0].0).abs() <= 1e-9 * unload[0].0.max(1e-300);
        let pivoting = if tie {
            let kept = (0..3)
                .find(|&m| m != unload[0].1 && m != unload[1].1)
                .unwrap_or(0);
            Pivoting::Single(kept)
        } else {
            let mut pair = (0..3).filter(|&m| m != lost);
            let (i, j) = (pair.next().unwrap_or(0), pair.next().unwrap_or(1));
            Pivoting::Pair(i, j)
        };
        Self::build(pocket, setting, pivoting, flow, g_dir, mass, weight)
    }

    /// The rolling motion over a chosen pair of supports, whatever the statics say.
    pub fn over_pair(pocket: &Pocket, setting: &Setting, i: usize, j: usize) -> Result<Self> {
        if i > 2 || j > 2 || i == j {
            return Err(PivotError::BadInput {
                what: "a pair needs two different support indices in 0..3",
            });
        }
        let (flow, g_dir) = setting.validate()?;
        let mass =
            setting.density * 4.0 / 3.0 * PI * positive("radius", pocket.grain.radius)?.powi(3);
        let weight = mass * setting.gravity.length();
        Self::build(
            pocket,
            setting,
            Pivoting::Pair(i, j),
            flow,
            g_dir,
            mass,
            weight,
        )
    }

    fn build(
        pocket: &Pocket,
        setting: &Setting,
        pivoting: Pivoting,
        flow: DVec3,
        g_dir: DVec3,
        mass: f64,
        weight: f64,
    ) -> Result<Self> {
        let p = pocket.grain.center;
        let r1 = pocket.grain.radius;
        let (axis_point, axis, contact_axis_distance, contact_cosine) = match pivoting {
            Pivoting::Pair(i, j) => {
                let (bi, bj) = (pocket.supports[i], pocket.supports[j]);
                let axis = direction("support pair axis", bj.center - bi.center)?;
                let foot = bi.center + (p - bi.center).dot(axis) * axis;
                // Rolling without slip on both contacts: the instantaneous axis joins them.
                let ci = p + r1 * (bi.center - p).normalize();
                let cj = p + r1 * (bj.center - p).normalize();
                let line = direction("contact line", cj - ci)?;
                let l = (p - ci).reject_from_normalized(line).length();
                let r = (p - foot).length();
                let cos = 0.5 * (r / (p - bi.center).length() + r / (p - bj.center).length());
                (foot, axis, l, cos)
            }
            Pivoting::Single(k) => {
                let b = pocket.supports[k].center;
                let horizontal = (b - p).reject_from(g_dir);
                let downstream = direction("horizontal offset of the single support", horizontal)?;
                (b, downstream.cross(g_dir).normalize(), r1, 1.0)
            }
        };
        let lever = p - axis_point;
        let path_radius = lever.length();
        if path_radius <= 0.0 {
            return Err(PivotError::Degenerate {
                what: "the grain centre lies on the rolling axis",
            });
        }
        let up = direction(
            "up in the rolling plane",
            (-g_dir).reject_from_normalized(axis),
        )?;
        let mut downstream = up.cross(axis);
        // Downstream is where the axis lies as seen from the centre.
        if downstream.dot(-lever) < 0.0 {
            downstream = -downstream;
        }
        let theta0 = lever.dot(up).atan2(-lever.dot(downstream));
        let force_components = (flow.dot(downstream), flow.dot(up));
        let gravity_components = (g_dir.dot(downstream), g_dir.dot(up));
        // Crest: dV/dθ = 0, i.e. the gravity component along the path vanishes.
        let (ag, bg) = gravity_components;
        let mut theta_crest = (-bg).atan2(ag);
        if theta_crest < theta0 {
            theta_crest += PI;
        }
        // The next pocket: the start mirrored in the plane through the axis normal to the bed
        // (the plane of the support centres).
        let s = &pocket.supports;
        let mut bed_normal = (s[1].center - s[0].center).cross(s[2].center - s[0].center);
        bed_normal = direction("bed normal", bed_normal)?;
        if bed_normal.dot(-g_dir) < 0.0 {
            bed_normal = -bed_normal;
        }
        let mirror_normal = direction("mirror plane", axis.cross(bed_normal))?;
        let landing_lever = lever - 2.0 * lever.dot(mirror_normal) * mirror_normal;
        let mut theta_landing = landing_lever.dot(up).atan2(-landing_lever.dot(downstream));
        if theta_landing < theta0 {
            theta_landing += 2.0 * PI;
        }
        let modified_mass = match setting.mass_model {
            MassModel::Rolling => mass * (1.0 + 0.4 * (r1 / contact_axis_distance).powi(2)),
            MassModel::Sliding => mass,
        };
        Ok(Self {
            pivoting,
            axis_point,
            axis,
            downstream,
            up,
            theta0,
            path_radius,
            contact_axis_distance,
            diameter: 2.0 * r1,
            mass,
            modified_mass,
            weight,
            gravity: setting.gravity.length(),
            force_components,
            gravity_components,
            theta_crest,
            theta_landing,
            contact_cosine,
        })
    }

    /// Tangential component (N) along the path at θ of the force F (N) plus the weight:
    /// m_mod R θ'' equals this.
    #[inline]
    pub fn tangential_force(&self, force: f64, theta: f64) -> f64 {
        force * tangential(self.force_components, theta)
            + self.weight * tangential(self.gravity_components, theta)
    }

    /// The net force along the path at θ (N) under a force F along the flow and a lift L (N,
    /// straight up, against gravity): as [`Pivot::tangential_force`] with the weight less the
    /// lift.
    #[inline]
    pub fn tangential_load(&self, force: f64, lift: f64, theta: f64) -> f64 {
        force * tangential(self.force_components, theta)
            + (self.weight - lift) * tangential(self.gravity_components, theta)
    }

    /// The radial support the rolling needs at θ with rate θ' under force F: the sum of the normal
    /// forces of the pivot contacts along the lever (N). Negative means contact is lost.
    #[inline]
    pub fn radial_support(&self, force: f64, theta: f64, theta_rate: f64) -> f64 {
        let (s, c) = theta.sin_cos();
        // Lever direction ρ = −cos θ ŝ + sin θ û; the supports push along +ρ.
        let radial = |comp: (f64, f64)| -comp.0 * c + comp.1 * s;
        -(force * radial(self.force_components) + self.weight * radial(self.gravity_components))
            - self.mass * self.path_radius * theta_rate * theta_rate
    }

    /// (cos θ − cos θ0, sin θ − sin θ0) for θ = θ0 + δ, without cancellation for small δ.
    #[inline]
    fn lever_change(&self, delta: f64) -> (f64, f64) {
        let half = 0.5 * delta;
        let mid = self.theta0 + half;
        let sh = half.sin();
        (-2.0 * mid.sin() * sh, 2.0 * mid.cos() * sh)
    }

    /// Potential gained (J) when θ = θ0 + δ; accurate for the smallest δ.
    #[inline]
    pub fn potential_by(&self, delta: f64) -> f64 {
        let (ag, bg) = self.gravity_components;
        let (dc, ds) = self.lever_change(delta);
        -self.weight * self.path_radius * (-ag * dc + bg * ds)
    }

    /// Work (J) of a constant force F when θ = θ0 + δ; accurate for the smallest δ.
    #[inline]
    pub fn work_by(&self, force: f64, delta: f64) -> f64 {
        let (af, bf) = self.force_components;
        let (dc, ds) = self.lever_change(delta);
        force * self.path_radius * (-af * dc + bf * ds)
    }

    /// Height-potential of the centre at θ relative to θ0 (J).
    #[inline]
    pub fn potential(&self, theta: f64) -> f64 {
        // V = −W ĝ·P, P = Q + R(−cos θ ŝ + sin θ û).
        self.potential_by(theta - self.theta0)
    }

    /// Work (J) done by a constant force F along the flow while the centre moves from θ0 to θ.
    #[inline]
    pub fn work(&self, force: f64, theta: f64) -> f64 {
        self.work_by(force, theta - self.theta0)
    }

    /// The energy to lift the centre from θ0 to the crest, W R (1 − sin θ0) on a level bed (J).
    pub fn climb_energy(&self) -> f64 {
        self.potential(self.theta_crest)
    }

    /// The height climbed from θ0 to the crest (m): R (1 − sin θ0) on a level bed.
    pub fn climb(&self) -> f64 {
        self.climb_energy() / self.weight
    }

    /// Static threshold F_s/W (paper Eq. 2a): the smallest force that starts the motion.
    pub fn static_threshold(&self) -> f64 {
        let drive = tangential(self.force_components, self.theta0);
        let resist = tangential(self.gravity_components, self.theta0);
        if drive <= 0.0 {
            f64::INFINITY
        } else {
            -resist / drive
        }
    }

    /// Mobility (paper Eq. 6 generalised): fraction of the climb reached at θ, (V(θ) − V0)/(V_crest − V0).
    pub fn mobility_at(&self, theta: f64) -> f64 {
        self.potential(theta) / self.climb_energy()
    }

    /// Free-fall time over one diameter t_ff = √(2 d/g) (s), the paper's time scale.
    pub fn free_fall_time(&self) -> f64 {
        (2.0 * self.diameter / self.gravity).sqrt()
    }

    /// The ratio of the friction the rolling needs to the normal support available at θ, θ', θ''
    /// under force F: the grain slips where it exceeds μ.
    ///
    /// Spin needs a tangential contact force f = (m_mod − m) R θ'' (the difference between the
    /// rolling and the free-sliding inertia); the pivot contacts carry normal forces whose sum is the
    /// radial support divided by the cosine between each contact normal and the lever.
    pub fn friction_demand(&self, force: f64, theta: f64, theta_rate: f64) -> f64 {
        let accel = self.tangential_force(force, theta) / (self.modified_mass * self.path_radius);
        let needed = (self.modified_mass - self.mass) * self.path_radius * accel.abs();
        let normal_sum = self.radial_support(force, theta, theta_rate) / self.contact_cosine;
        if normal_sum <= 0.0 {
            f64::INFINITY
        } else {
            needed / normal_sum
        }
    }
}

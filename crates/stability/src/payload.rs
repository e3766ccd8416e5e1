//! Payloads: trials and/or geometry, from JSON (issue 4, items 5 and 7).

use serde::Deserialize;

use crate::balance::{BalanceCondition, MassDistribution, SupportLine, SupportRegion};
use crate::error::{check, Result, StabilityError};
use crate::geometry::{unit, Geometry, Part, Shape, MAX_LENGTH, MIN_LENGTH};
use crate::limits::{combine, LimitReport, LimitSettings, LimitSource, TrayLimits, TrialStatistic};
use crate::rocking::Block;
use crate::trials::{TippingTrials, TrialSummary};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadFile {
    name: String,
    #[serde(default)]
    friction: Option<f64>,
    #[serde(default)]
    tipping_trials: Option<TippingTrials>,
    #[serde(default)]
    parts: Option<Vec<PartFile>>,
    #[serde(default)]
    footprint_length: Option<f64>,
    #[serde(default)]
    uncertainty: Option<UncertaintyFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UncertaintyFile {
    #[serde(default)]
    com: Option<[f64; 3]>,
    #[serde(default)]
    mass: Option<[f64; 2]>,
    #[serde(default)]
    friction: Option<[f64; 2]>,
}

/// What is not known exactly of a payload (issue 26): the verdicts hold for
/// every parameter set in this box. Plain data; [`Payload::with_uncertainty`]
/// checks it against the payload.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Uncertainty {
    /// The largest offset of the centre of mass from its nominal place
    /// along each payload axis (m): it may sit anywhere in `c +- com`.
    /// Needs parts (the trials give tipping angles, not a centre of mass).
    pub com: [f64; 3],
    /// The mass range (kg), `0 < lo <= hi`, containing the parts' mass;
    /// the drag's deceleration is judged at `lo`.
    pub mass: Option<[f64; 2]>,
    /// The friction range, within `[MIN_FRICTION, MAX_FRICTION]`,
    /// containing the payload's friction if it gives one; sliding is
    /// judged at `lo`.
    pub friction: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PartFile {
    #[serde(rename = "box", default)]
    cuboid: Option<BoxFile>,
    #[serde(default)]
    cylinder: Option<CylinderFile>,
    mass: f64,
    position: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxFile {
    size: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CylinderFile {
    radius: f64,
    height: f64,
}

/// The largest friction coefficient accepted: 10, far above rubber on
/// rubber (about 1-2).
pub const MAX_FRICTION: f64 = 10.0;

/// The smallest friction coefficient accepted: 1e-3 (ice on ice is about
/// 0.02). Its sliding limit, 0.0069 m/s^2 at the default margin, already
/// stretches a 0.4 m move to 15 s; at 0 nothing can be moved at all.
pub const MIN_FRICTION: f64 = 1e-3;

/// The largest mass an uncertain payload's range may reach (kg): 1e6.
const MAX_MASS: f64 = 1e6;

/// `mu` within `[MIN_FRICTION, MAX_FRICTION]`.
fn check_friction(mu: f64) -> Result<f64> {
    let ok = (MIN_FRICTION..=MAX_FRICTION).contains(&mu);
    check("friction", mu, ok, "in [1e-3, 10]")
}

/// An object to carry: what is known of its tipping (inclined-plane trials
/// along its `x` axis), its geometry (parts), or both, and its friction.
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    name: String,
    friction: Option<f64>,
    trials: Option<TippingTrials>,
    geometry: Option<Geometry>,
    footprint_length: Option<f64>,
    uncertainty: Option<Uncertainty>,
}

impl Payload {
    /// Build and validate a payload. At least one of `trials` and `parts`
    /// is required; `footprint_length` (m, along `x`) is only needed for the
    /// rocking block of a payload without parts.
    ///
    /// # Errors
    /// [`StabilityError::NoDescription`], and every error of
    /// [`Geometry::new`] and [`TrialSummary::from_angles`], naming the field.
    pub fn new(
        name: &str,
        friction: Option<f64>,
        trials: Option<TippingTrials>,
        parts: Option<Vec<Part>>,
        footprint_length: Option<f64>,
    ) -> Result<Self> {
        if trials.is_none() && parts.is_none() {
            return Err(StabilityError::NoDescription {
                name: name.to_string(),
            });
        }
        if let Some(mu) = friction {
            check_friction(mu)?;
        }
        if let Some(length) = footprint_length {
            check(
                "footprint_length",
                length,
                (MIN_LENGTH..=MAX_LENGTH).contains(&length),
                "in [1e-6, 100] m",
            )?;
        }
        if let Some(trials) = &trials {
            trials.summarize(crate::PAPER_GRAVITY)?;
        }
        let geometry = parts.map(|p| Geometry::new(name, p)).transpose()?;
        Ok(Self {
            name: name.to_string(),
            friction,
            trials,
            geometry,
            footprint_length,
            uncertainty: None,
        })
    }

    /// The same payload, known only within `uncertainty`: its support
    /// region shrinks to what holds for every centre of mass in the box
    /// (each edge's lever less the box's reach towards it, `|n_x| d_x + |n_y|
    /// d_y`, over the height raised by `d_z`: `g (b - d) / (h + d_z)` in
    /// closed form, the worst vertex), sliding is judged at the lowest
    /// friction and the drag at the lowest mass.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] naming the field (`uncertainty.com`,
    /// `uncertainty.mass`, `uncertainty.friction`): negative or not finite
    /// offsets, a centre of mass that could reach the tray (`d_z >= h`),
    /// an offset without parts, a range that is reversed, out of bounds or
    /// misses the nominal value.
    pub fn with_uncertainty(&self, uncertainty: Uncertainty) -> Result<Self> {
        let [dx, dy, dz] = uncertainty.com;
        for (name, d) in [
            ("uncertainty.com", dx),
            ("uncertainty.com", dy),
            ("uncertainty.com", dz),
        ] {
            check(
                name,
                d,
                (0.0..=MAX_LENGTH).contains(&d),
                "in [0, 100] m (an offset each way)",
            )?;
        }
        if uncertainty.com != [0.0; 3] {
            match &self.geometry {
                None => {
                    return Err(StabilityError::InvalidValue {
                        field: "uncertainty.com".into(),
                        value: dx.max(dy).max(dz),
                        requirement: "0 without parts (the trials give tipping angles, not a \
                                      centre of mass to move)",
                    })
                }
                Some(g) => {
                    let c = g.centre_of_mass();
                    check(
                        "uncertainty.com",
                        dz,
                        dz < c[2],
                        "below the centre of mass's height (the z offset)",
                    )?;
                    // the box must stay inside the footprint: every edge
                    // keeps a lever (else nothing can be moved towards it)
                    for (outward, lever) in g.edge_levers(c) {
                        let reach = outward[0].abs() * dx + outward[1].abs() * dy;
                        check(
                            "uncertainty.com",
                            dx.max(dy),
                            reach < lever,
                            "a box inside the footprint (x and y offsets short of every edge)",
                        )?;
                    }
                }
            }
        }
        if let Some([lo, hi]) = uncertainty.mass {
            check(
                "uncertainty.mass",
                lo,
                lo > 0.0 && lo <= MAX_MASS,
                "positive and at most 1e6 kg (the range's lower end)",
            )?;
            check(
                "uncertainty.mass",
                hi,
                hi >= lo && hi <= MAX_MASS,
                "at least the range's lower end and at most 1e6 kg",
            )?;
            if let Some(g) = &self.geometry {
                let m = g.mass();
                check(
                    "uncertainty.mass",
                    m,
                    (lo..=hi).contains(&m),
                    "a range containing the parts' mass (kg)",
                )?;
            }
        }
        if let Some([lo, hi]) = uncertainty.friction {
            check_friction(lo).map_err(|e| rename(e, "uncertainty.friction"))?;
            check_friction(hi).map_err(|e| rename(e, "uncertainty.friction"))?;
            check(
                "uncertainty.friction",
                hi,
                hi >= lo,
                "at least the lower friction",
            )?;
            if let Some(mu) = self.friction {
                check(
                    "uncertainty.friction",
                    mu,
                    (lo..=hi).contains(&mu),
                    "a range containing the payload's friction",
                )?;
            }
        }
        Ok(Self {
            uncertainty: Some(uncertainty),
            ..self.clone()
        })
    }

    /// What is not known exactly of the payload, if anything.
    pub fn uncertainty(&self) -> Option<&Uncertainty> {
        self.uncertainty.as_ref()
    }

    /// The payload as if it were known exactly (its nominal values).
    pub fn nominal(&self) -> Self {
        Self {
            uncertainty: None,
            ..self.clone()
        }
    }

    /// The friction the verdicts use: the lowest of the uncertainty's
    /// range, else the payload's.
    fn judged_friction(&self) -> Option<f64> {
        self.uncertainty
            .and_then(|u| u.friction)
            .map(|[lo, _]| lo)
            .or(self.friction)
    }

    /// Parse the JSON schema of the crate README (unknown fields rejected).
    ///
    /// ```
    /// let json = r#"{"name": "cube", "friction": 0.5,
    ///   "parts": [{"box": {"size": [0.1, 0.1, 0.1]}, "mass": 1.0, "position": [0, 0, 0.05]}]}"#;
    /// let cube = waiter_stability::Payload::from_json(json)?;
    /// let report = cube.limits([1.0, 0.0], &Default::default())?;
    /// // Uniform cube: tan(theta*) = half-length / half-height = 1.
    /// assert!((report.speed_up.tipping_angle - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    /// assert!((report.limits.speed_up - 0.7 * 0.5 * 9.81).abs() < 1e-12); // sliding wins
    /// # Ok::<(), waiter_stability::StabilityError>(())
    /// ```
    ///
    /// # Errors
    /// [`StabilityError::Json`] for malformed JSON or a schema mismatch
    /// (serde's message names the field, line and column), then every error
    /// of [`Payload::new`].
    pub fn from_json(text: &str) -> Result<Self> {
        let file: PayloadFile =
            serde_json::from_str(text).map_err(|source| StabilityError::Json { source })?;
        let parts = file
            .parts
            .map(|parts| {
                parts
                    .into_iter()
                    .enumerate()
                    .map(|(i, p)| {
                        let shape = match (p.cuboid, p.cylinder) {
                            (Some(b), None) => Shape::Box { size: b.size },
                            (None, Some(c)) => Shape::Cylinder {
                                radius: c.radius,
                                height: c.height,
                            },
                            _ => {
                                return Err(StabilityError::PartShape {
                                    field: format!("parts[{i}]"),
                                })
                            }
                        };
                        Ok(Part {
                            shape,
                            mass: p.mass,
                            position: p.position,
                        })
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .transpose()?;
        let payload = Self::new(
            &file.name,
            file.friction,
            file.tipping_trials,
            parts,
            file.footprint_length,
        )?;
        match file.uncertainty {
            None => Ok(payload),
            Some(u) => payload.with_uncertainty(Uncertainty {
                com: u.com.unwrap_or([0.0; 3]),
                mass: u.mass,
                friction: u.friction,
            }),
        }
    }

    /// The payload's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Static friction coefficient the verdicts use, if known: the lowest
    /// of an uncertain payload's range.
    pub fn friction(&self) -> Option<f64> {
        self.judged_friction()
    }

    /// The same payload with friction coefficient `mu` between it and the
    /// tray (replacing the file's, if any): sliding is then judged.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] naming `friction` for a `mu`
    /// outside `[MIN_FRICTION, MAX_FRICTION]` or not finite.
    pub fn with_friction(&self, mu: f64) -> Result<Self> {
        check_friction(mu)?;
        if let Some([lo, hi]) = self.uncertainty.and_then(|u| u.friction) {
            check(
                "friction",
                mu,
                (lo..=hi).contains(&mu),
                "within the uncertainty's friction range",
            )?;
        }
        Ok(Self {
            friction: Some(mu),
            ..self.clone()
        })
    }

    /// The inclined-plane trials, if any.
    pub fn trials(&self) -> Option<&TippingTrials> {
        self.trials.as_ref()
    }

    /// The geometry, if the payload has parts.
    pub fn geometry(&self) -> Option<&Geometry> {
        self.geometry.as_ref()
    }

    /// The balance condition of this payload ([`BalanceCondition`]): the
    /// support region from the footprint's edges (with parts) intersected
    /// with the trials' two lines along `x` (with trials), the friction
    /// coefficient, and the mass distribution (with parts).
    ///
    /// The trials' lines use the statistic `settings.trial_statistic` of
    /// the per-trial accelerations `g tan(theta)` at `settings.gravity`.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a bad setting.
    pub fn balance(&self, settings: &LimitSettings) -> Result<BalanceCondition> {
        settings.validate()?;
        let gravity = settings.gravity;
        let mut lines = Vec::new();
        let [dx, dy, dz] = self.uncertainty.map_or([0.0; 3], |u| u.com);
        if let Some(geometry) = &self.geometry {
            let c = geometry.centre_of_mass();
            // the worst vertex of the centre of mass's box: raised by d_z,
            // and towards each edge by the box's reach along its normal
            let h = c[2] + dz;
            for (outward, distance) in geometry.edge_levers(c) {
                let reach = outward[0].abs() * dx + outward[1].abs() * dy;
                let lever = (distance - reach).max(0.0);
                // p = c - h sigma: the zero-moment point reaches this edge
                // when (-outward) . sigma = lever / h.
                lines.push(SupportLine {
                    normal: [-outward[0], -outward[1]],
                    critical: gravity * lever / h,
                    source: LimitSource::Geometry,
                });
            }
        }
        if let Some(trials) = &self.trials {
            let (backward, forward) = trials.summarize(gravity)?;
            let pick = |s: &TrialSummary| match settings.trial_statistic {
                TrialStatistic::Mean => s.mean_acceleration,
                TrialStatistic::MostConservative => s.min_acceleration,
            };
            // Speeding up along +x tips the object backward (towards -x):
            // sigma_x <= tan(theta_back); braking: -sigma_x <= tan(theta_front).
            lines.push(SupportLine {
                normal: [1.0, 0.0],
                critical: pick(&backward),
                source: LimitSource::Trials,
            });
            lines.push(SupportLine {
                normal: [-1.0, 0.0],
                critical: pick(&forward),
                source: LimitSource::Trials,
            });
        }
        let region = SupportRegion::new(lines, gravity)?;
        let mass = self.geometry.as_ref().map(|g| MassDistribution {
            centre_of_mass: g.centre_of_mass(),
            inertia_per_mass: g.inertia_per_mass(),
        });
        BalanceCondition::new(region, self.judged_friction(), mass)
    }

    /// The limits for a move along the horizontal `direction` (payload
    /// frame; normalised here), on a level tray.
    ///
    /// The tipping limits are how far the support region
    /// ([`Payload::balance`]) reaches along `+direction` (speed-up) and
    /// `-direction` (braking): along the trials' axis exactly the trials'
    /// statistic (Table III), elsewhere never above what the trials and the
    /// geometry each support, and continuous in the direction. The limit of
    /// each section is `margin * min(g tan(theta*) - F_drag / m, g mu)`,
    /// never below 0.
    ///
    /// # Errors
    /// [`StabilityError::InvalidValue`] for a bad direction or setting,
    /// [`StabilityError::DirectionNotCovered`] for a direction that no
    /// support line bounds (off the trials' axis without parts, a payload
    /// of trials only sideways), [`StabilityError::MassUnknown`] for drag
    /// without parts.
    pub fn limits(&self, direction: [f64; 2], settings: &LimitSettings) -> Result<LimitReport> {
        self.limits_with(&self.balance(settings)?, direction, settings)
    }

    /// [`Payload::limits`] with the payload's balance condition at
    /// `settings` already built (`balance` must be
    /// `self.balance(settings)?`: a cylinder's has 4,096 lines to build).
    ///
    /// # Errors
    /// As [`Payload::limits`].
    pub fn limits_with(
        &self,
        balance: &BalanceCondition,
        direction: [f64; 2],
        settings: &LimitSettings,
    ) -> Result<LimitReport> {
        let u = unit(direction)?;
        let (speed_up, braking) = balance.region().tipping_limits(u)?;
        let force = settings.drag.force()?;
        let drag_deceleration = if force > 0.0 {
            match &self.geometry {
                // the lightest the payload may be: the most drag per kg
                Some(g) => {
                    force
                        / self
                            .uncertainty
                            .and_then(|u| u.mass)
                            .map_or(g.mass(), |[lo, _]| lo)
                }
                None => return Err(StabilityError::MassUnknown { what: "drag" }),
            }
        } else {
            0.0
        };
        let sliding_acceleration = self.judged_friction().map(|mu| settings.gravity * mu);
        let limits = TrayLimits {
            speed_up: combine(
                speed_up.critical_acceleration,
                sliding_acceleration,
                drag_deceleration,
                settings.margin,
            ),
            braking: combine(
                braking.critical_acceleration,
                sliding_acceleration,
                drag_deceleration,
                settings.margin,
            ),
        };
        Ok(LimitReport {
            speed_up,
            braking,
            sliding_acceleration,
            drag_deceleration,
            limits,
            stability_index: self.geometry.as_ref().map(Geometry::stability_index),
        })
    }

    /// The rigid block that [`crate::simulate`] rocks for a move along
    /// `direction`.
    ///
    /// For a payload with trials, the block is the equivalent one its
    /// support region implies along `direction` (in every direction, so
    /// that the block changes continuously with it): with
    /// `t_b = a_speed_up / g`, `t_f = a_braking / g` from
    /// [`Payload::limits`]'s static tipping limits and
    /// the footprint length `L` along the move (from the parts, else
    /// `footprint_length`), `h = L / (t_b + t_f)`, `b_rear = h t_b`,
    /// `b_front = h t_f`, a uniform block of length `L` and height `2 h`
    /// ([`Block::uniform`]), mass from the parts (1 kg without: the motion
    /// does not depend on it). Otherwise the geometry gives `h`, the levers
    /// and the inertia directly.
    ///
    /// # Errors
    /// As [`Payload::limits`], and [`StabilityError::FootprintUnknown`].
    pub fn rocking_block(&self, direction: [f64; 2], gravity: f64) -> Result<Block> {
        let settings = LimitSettings {
            gravity,
            ..LimitSettings::default()
        };
        let u = unit(direction)?;
        if self.trials.is_some() {
            let balance = self.balance(&settings)?;
            let (speed_up, braking) = balance.region().tipping_limits(u)?;
            let length = match (&self.geometry, self.footprint_length) {
                (Some(g), _) => {
                    let s = g.support(u)?;
                    s.rear + s.front
                }
                (None, Some(length)) => length,
                (None, None) => return Err(StabilityError::FootprintUnknown),
            };
            let tb = speed_up.critical_acceleration / gravity;
            let tf = braking.critical_acceleration / gravity;
            let height = length / (tb + tf);
            let mass = self.geometry.as_ref().map_or(1.0, Geometry::mass);
            return Ok(Block::uniform(height, height * tb, height * tf, mass));
        }
        let Some(geometry) = &self.geometry else {
            return Err(StabilityError::DirectionNotCovered {
                x: direction[0],
                y: direction[1],
            });
        };
        let support = geometry.support(u)?;
        // an uncertain centre of mass: the worst vertex of its box, raised
        // and towards each edge by the box's reach along the move (the
        // block's levers shrink as the support region's do)
        let [dx, dy, dz] = self.uncertainty.map_or([0.0; 3], |u| u.com);
        let reach = u[0].abs() * dx + u[1].abs() * dy;
        Ok(Block {
            height: support.height + dz,
            rear: (support.rear - reach).max(0.0),
            front: (support.front - reach).max(0.0),
            mass: geometry.mass(),
            inertia: geometry.rocking_inertia(u)?,
        })
    }
}

/// `error` with its field renamed to `name`.
fn rename(error: StabilityError, name: &'static str) -> StabilityError {
    match error {
        StabilityError::InvalidValue {
            value, requirement, ..
        } => StabilityError::InvalidValue {
            field: name.to_string(),
            value,
            requirement,
        },
        other => other,
    }
}

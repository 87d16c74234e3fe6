//! What a run means for a clinician: per canal, the peak response and the positional
//! response while the head is still (latency, duration, peak), and where each
//! otoconium ended up.

use crate::otoconia::{Event, Location};
use crate::simulation::SimOutput;

/// Head speeds below this count as "still", deg/s.
pub(crate) const STILL_DPS: f64 = 2.0;

/// A response above threshold while the head was still.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PositionalResponse {
    /// When the still period began (the head reached the position), s.
    pub still_from_s: f64,
    /// First time the excitation exceeded the threshold, s.
    pub onset_s: f64,
    /// `onset_s - still_from_s`, s.
    pub latency_s: f64,
    /// How long it stayed above threshold, s.
    pub duration_s: f64,
    /// Largest excitation in that window, pL (signed: + excites).
    pub peak_pl: f64,
    /// When the peak occurred, s.
    pub peak_t_s: f64,
    /// Equivalent head velocity at the peak, deg/s.
    pub peak_equivalent_dps: f64,
}

/// One canal's response to a run. Excitation is the displaced endolymph volume times
/// the canal's excitation sign (+ excites its afferents), in pL (1 pL = 1e-15 m^3).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CanalSummary {
    /// The canal's name, e.g. `right-posterior` ([`crate::geometry::CanalId::name`]).
    pub canal: String,
    /// Largest |excitation| over the run, signed, pL.
    pub peak_pl: f64,
    /// When that peak occurred, s.
    pub peak_t_s: f64,
    /// Cupula apex deflection at that peak, um.
    pub peak_apex_um: f64,
    /// Equivalent head velocity at that peak (the nystagmus-strength proxy of
    /// [`crate::simulation::CanalTrace::equivalent_velocity_dps`]), deg/s, signed like
    /// the excitation.
    pub peak_equivalent_dps: f64,
    /// The strongest response of the otoconia's share of the excitation above
    /// threshold while the head was still (what positional nystagmus comes from);
    /// `None` without otoconia.
    pub positional_response: Option<PositionalResponse>,
    /// Largest |otoconia share| of the excitation, signed, pL (0 without otoconia).
    pub otoconia_peak_pl: f64,
}

/// Where one otoconium started and ended, and what happened to it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OtoconiumSummary {
    /// Its index in the setup's otoconia.
    pub id: usize,
    /// Its radius, um (volume-equivalent for a clump).
    pub radius_um: f64,
    /// How many otoconia it is (1, or a clump's members).
    pub members: usize,
    /// Its mass, ng.
    pub mass_ng: f64,
    /// Attached to the cupula (cupulolithiasis) rather than loose.
    pub attached: bool,
    /// For an attached one, the face of the cupula it sits on (`canal side`,
    /// `utricular side`; `None` on the mid-plane or loose).
    pub attachment: Option<&'static str>,
    /// Where it was at t = 0, in words (`right-posterior canal, 0.50 mm from the cupula`).
    pub start: String,
    /// Where it was at the end, in words.
    pub final_location: String,
    /// It ended in the utricle.
    pub repositioned: bool,
    /// What the maneuver did with it, as a clinician would say it: `repositioned into
    /// the right utricle at 41.2 s`, `still in the right-posterior canal, 3.10 mm from
    /// the cupula (not cleared)`, `reached the right-posterior cupula (not cleared)`.
    pub verdict: String,
    /// Its events, one line each ([`crate::otoconia::Event::describe`]).
    pub events: Vec<String>,
}

/// What a run means for a clinician (see the module documentation); the host writes it
/// as a canal run's `summary.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Integrator steps taken.
    pub steps: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// The integrator's name (`exponential`, `tr-bdf2`, `rk4`).
    pub integrator: String,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// Simulated time per wall time.
    pub real_time_factor: f64,
    /// The |excitation| above which a positional response counts, pL (scene default
    /// 30, about the perception threshold per Squires et al. 2004).
    pub threshold_pl: f64,
    /// One summary per simulated canal, in the run's order.
    pub canals: Vec<CanalSummary>,
    /// One summary per otoconium, by id.
    pub otoconia: Vec<OtoconiumSummary>,
    /// The fraction of the loose otoconia's mass that ended in a utricle (0 to 1):
    /// what a maneuver cleared. `None` without loose otoconia.
    pub clearance: Option<f64>,
    /// The positional nystagmus: the eyes' slow phase above its threshold while the
    /// head is held still ([`crate::eye`]); filled by [`clinical`].
    pub nystagmus: Vec<crate::eye::Nystagmus>,
    /// What the reader of the results should know about where the head motion came
    /// from (e.g. no gyroscope: yaw not observable); not written when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// The repositioned fraction of the loose otoconia's mass, if there are any.
fn clearance(otoconia: &[OtoconiumSummary]) -> Option<f64> {
    let loose = otoconia.iter().filter(|o| !o.attached);
    let (moved, all) = loose.fold((0.0, 0.0), |(m, a), o| {
        (
            m + if o.repositioned { o.mass_ng } else { 0.0 },
            a + o.mass_ng,
        )
    });
    (all > 0.0).then(|| moved / all)
}

/// The verdict of an otoconium from where it ended ([`OtoconiumSummary::verdict`]).
fn verdict(
    attached: bool,
    radius_m: f64,
    first: Option<&Location>,
    last: Option<&Location>,
    events: &[&Event],
) -> String {
    let canal_of = |l: Option<&Location>| match l {
        Some(Location::Canal { canal, .. }) => Some(*canal),
        _ => None,
    };
    if let (Some(from), Some(to)) = (canal_of(first), canal_of(last)) {
        if from != to && !attached {
            return format!(
                "moved from the {from} into the {to} canal (canal conversion; not cleared): {}",
                last.map(Location::describe).unwrap_or_default()
            );
        }
    }
    let entered_utricle = events
        .iter()
        .rev()
        .find(|e| matches!(e.kind, crate::otoconia::EventKind::EnteredUtricle { .. }));
    match last {
        Some(Location::Utricle { .. }) => match entered_utricle {
            Some(e) => format!(
                "repositioned into the {} at {:.1} s",
                last.map(Location::describe).unwrap_or_default(),
                e.t_s
            ),
            None => format!(
                "in the {} (repositioned)",
                last.map(Location::describe).unwrap_or_default()
            ),
        },
        Some(Location::Canal { canal, .. }) if attached => {
            format!("attached to the {canal} cupula (cupulolithiasis; not cleared)")
        }
        // Resting within a diameter of the cupula: against it.
        Some(Location::Canal { canal, s_m }) if *s_m <= 2.0 * radius_m => {
            format!("reached the {canal} cupula (not cleared)")
        }
        Some(l @ (Location::Canal { .. } | Location::Crus { .. })) => {
            format!("still in the {} (not cleared)", l.describe())
        }
        None => "no trajectory".to_string(),
    }
}

/// A run as a clinician reads it: the [`summarize`] summary with its positional
/// nystagmus, and the eyes' slow phase over the whole run (`eye.csv`).
pub fn clinical(
    out: &SimOutput,
    threshold_pl: f64,
    eye: &crate::eye::EyeParams,
) -> (Summary, crate::eye::EyeTrace) {
    let mut s = summarize(out, threshold_pl);
    let trace = crate::eye::slow_phase(out, eye);
    s.nystagmus = crate::eye::nystagmus(out, &trace, eye);
    (s, trace)
}

/// Summarises a run: peaks per canal, the positional response of the otoconia's share
/// of the excitation above `threshold_pl` (pL) while the head turns slower than
/// 2 deg/s, and each otoconium's fate.
pub fn summarize(out: &SimOutput, threshold_pl: f64) -> Summary {
    let t = &out.t_s;
    let still: Vec<bool> = out.head_speed_dps.iter().map(|w| *w < STILL_DPS).collect();
    let canals = out
        .canals
        .iter()
        .map(|c| {
            let pl: Vec<f64> = c.excitation_m3.iter().map(|v| v * 1e15).collect();
            let oto_pl: Vec<f64> = c.otoconia_excitation_m3.iter().map(|v| v * 1e15).collect();
            let has_otoconia = !out.otoconia.is_empty();
            let oto_peak =
                oto_pl
                    .iter()
                    .copied()
                    .fold(0.0f64, |b, v| if v.abs() > b.abs() { v } else { b });
            let per_pl = out.equivalent_dps_per_m3 * 1e-15;
            let positional_source = &oto_pl;
            let eq: Vec<f64> = positional_source.iter().map(|p| p * per_pl).collect();
            let (i_peak, _) = pl.iter().enumerate().fold((0, 0.0f64), |best, (i, v)| {
                if v.abs() > best.1 {
                    (i, v.abs())
                } else {
                    best
                }
            });
            CanalSummary {
                canal: c.canal.name().to_string(),
                peak_pl: pl.get(i_peak).copied().unwrap_or(0.0),
                peak_t_s: t.get(i_peak).copied().unwrap_or(0.0),
                peak_apex_um: c
                    .volume_m3
                    .get(i_peak)
                    .map_or(0.0, |v| v.abs() * out.apex_per_volume_m_per_m3 * 1e6),
                peak_equivalent_dps: c
                    .equivalent_velocity_dps
                    .get(i_peak)
                    .copied()
                    .unwrap_or(0.0),
                // Without otoconia there is no positional response to speak of: what
                // remains while still is the decay of the motion's own response.
                positional_response: has_otoconia
                    .then(|| positional(t, &still, positional_source, &eq, threshold_pl))
                    .flatten(),
                otoconia_peak_pl: oto_peak,
            }
        })
        .collect();
    let otoconia: Vec<OtoconiumSummary> = out
        .otoconia
        .iter()
        .map(|o| {
            let events: Vec<&Event> = out.events.iter().filter(|e| e.otoconium == o.id).collect();
            OtoconiumSummary {
                id: o.id,
                radius_um: o.params.radius_m * 1e6,
                members: o.params.members,
                mass_ng: o.params.mass_kg() * 1e12,
                attached: o.attached,
                attachment: if o.attached { o.face.name() } else { None },
                start: o
                    .location
                    .first()
                    .map(Location::describe)
                    .unwrap_or_default(),
                final_location: o
                    .location
                    .last()
                    .map(Location::describe)
                    .unwrap_or_default(),
                repositioned: matches!(o.location.last(), Some(Location::Utricle { .. })),
                verdict: verdict(
                    o.attached,
                    o.params.radius_m,
                    o.location.first(),
                    o.location.last(),
                    &events,
                ),
                events: events.iter().map(|e| e.describe()).collect(),
            }
        })
        .collect();
    let duration = t.last().copied().unwrap_or(0.0);
    let clearance = clearance(&otoconia);
    Summary {
        duration_s: duration,
        steps: out.steps,
        dt_s: out.dt_s,
        integrator: out.integrator.to_string(),
        wall_time_s: out.wall_time_s,
        real_time_factor: if out.wall_time_s > 0.0 {
            duration / out.wall_time_s
        } else {
            f64::INFINITY
        },
        threshold_pl,
        canals,
        otoconia,
        clearance,
        nystagmus: Vec::new(),
        notes: Vec::new(),
    }
}

/// The strongest above-threshold window that begins while the head is still.
fn positional(
    t: &[f64],
    still: &[bool],
    pl: &[f64],
    eq: &[f64],
    threshold: f64,
) -> Option<PositionalResponse> {
    let mut best: Option<PositionalResponse> = None;
    let mut i = 0;
    while i < t.len() {
        if !still[i] {
            i += 1;
            continue;
        }
        let from = i;
        while i < t.len() && still[i] {
            i += 1;
        }
        let period = from..i;
        let mut j = period.start;
        while j < period.end {
            if pl[j].abs() > threshold {
                let onset = j;
                let mut peak = j;
                while j < period.end && pl[j].abs() > threshold {
                    if pl[j].abs() > pl[peak].abs() {
                        peak = j;
                    }
                    j += 1;
                }
                let end = j.min(t.len() - 1);
                let r = PositionalResponse {
                    still_from_s: t[from],
                    onset_s: t[onset],
                    latency_s: t[onset] - t[from],
                    duration_s: t[end] - t[onset],
                    peak_pl: pl[peak],
                    peak_t_s: t[peak],
                    peak_equivalent_dps: eq[peak],
                };
                if best
                    .as_ref()
                    .is_none_or(|b| r.peak_pl.abs() > b.peak_pl.abs())
                {
                    best = Some(r);
                }
            } else {
                j += 1;
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn otoconium(id: usize, mass_ng: f64, attached: bool, repositioned: bool) -> OtoconiumSummary {
        OtoconiumSummary {
            id,
            radius_um: 1.0,
            members: 1,
            mass_ng,
            attached,
            attachment: None,
            start: String::new(),
            final_location: String::new(),
            repositioned,
            verdict: String::new(),
            events: Vec::new(),
        }
    }

    /// Clearance weighs by mass and leaves attached otoconia out: 1 of 1 + 8 ng
    /// repositioned is 1/9; none loose is no clearance.
    #[test]
    fn clearance_is_the_mass_fraction_of_the_loose_otoconia() {
        let c = clearance(&[
            otoconium(0, 1.0, false, true),
            otoconium(1, 8.0, false, false),
            otoconium(2, 27.0, true, true),
        ]);
        assert!((c.unwrap() - 1.0 / 9.0).abs() < 1e-15);
        assert_eq!(clearance(&[otoconium(0, 1.0, true, false)]), None);
        assert_eq!(clearance(&[]), None);
    }
}

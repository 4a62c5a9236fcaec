//! From a [`Scene`] to TOML text that [`Scene::parse`] reads back to the
//! same scene: the committed scene files are the case builders' scenes
//! written by [`Scene::to_toml`].
//!
//! Numbers are written as a person would type them ([`typed`]): the noise
//! of arithmetic on typed constants is dropped (`3.0 * 0.1` is written
//! `0.3`, not `0.30000000000000004`), every other value is written exactly
//! (shortest round-trip form), so that the file builds exactly the model
//! of the scene it came from.

use super::*;

/// Significant digits a value is rounded to when looking for the decimal
/// a person typed [-]: float arithmetic on typed constants leaves noise
/// below the 15th digit.
const ROUND_DIGITS: usize = 12;
/// Most significant digits of a typed decimal [-]: a rounded value with
/// more is taken for a value of its own (`0.1 / 24`), not for noise.
const TYPED_DIGITS: usize = 10;

/// The value a person would type for `x`: `x` rounded to 12 significant
/// digits when that leaves a decimal of at most 10 significant digits
/// (`0.30000000000000004` -> `0.3`, `36420.00000000001` -> `36420`), else
/// `x` itself (`0.004166666666666667`, `1.2020815280171309e-9`: values of
/// their own, kept exact). The case builders pass every value they compute
/// through it, so that a scene and its file hold the same numbers.
pub fn typed(x: f64) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    let rounded = format!("{x:.prec$e}", prec = ROUND_DIGITS - 1);
    let r: f64 = rounded.parse().unwrap_or(x);
    if significant_digits(r) <= TYPED_DIGITS {
        r
    } else {
        x
    }
}

/// Significant digits of the shortest round-trip form of `x`.
fn significant_digits(x: f64) -> usize {
    let s = format!("{x:e}");
    let mantissa = s.split('e').next().unwrap_or("");
    mantissa.chars().filter(char::is_ascii_digit).count()
}

/// `x` as written in a scene file: [`typed`], in decimal notation from
/// 1e-3 to 1e6 and in exponent notation outside (`2e-6`, `6.9e10`).
pub(crate) fn number(x: f64) -> String {
    let x = typed(x);
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x:?}")
    }
}

/// `[a, b, c]` with `fmt` for each number.
pub(crate) fn list(x: &[f64], fmt: fn(f64) -> String) -> String {
    let items: Vec<String> = x.iter().map(|&c| fmt(c)).collect();
    format!("[{}]", items.join(", "))
}

/// A selection as an inline table, `fmt` for the numbers (the writer's
/// [`number`], or the messages' exponent form).
pub(crate) fn select_text(s: &SelectDef, fmt: fn(f64) -> String) -> String {
    match s {
        SelectDef::All => "{ all = true }".into(),
        SelectDef::Face { axis, max } => format!(
            "{{ face = \"{}_{}\" }}",
            AXES[*axis],
            if *max { "max" } else { "min" }
        ),
        SelectDef::Box { min, max } => {
            format!("{{ min = {}, max = {} }}", list(min, fmt), list(max, fmt))
        }
        SelectDef::Nearest(p) => format!("{{ nearest = {} }}", list(p, fmt)),
        SelectDef::Ball { center, radius } => format!(
            "{{ center = {}, radius = {} }}",
            list(center, fmt),
            fmt(*radius)
        ),
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// `{ x = .., z = .. }` of `(component, value)` pairs.
fn components(c: &[(usize, f64)]) -> String {
    let items: Vec<String> = c
        .iter()
        .map(|(k, v)| format!("{} = {}", AXES[*k], number(*v)))
        .collect();
    format!("{{ {} }}", items.join(", "))
}

/// Text of one scene file, table by table.
struct Text<'s> {
    scene: &'s Scene,
    out: String,
}

impl Text<'_> {
    /// A table header (`[name]` or `[[name]]`) with the comment of `key`
    /// above it, after a blank line.
    fn table(&mut self, key: &str, header: &str) {
        self.out.push('\n');
        if let Some(c) = self.scene.comments.get(key) {
            for line in c.lines() {
                self.out.push_str(&format!("# {line}\n"));
            }
        }
        self.out.push_str(header);
        self.out.push('\n');
    }

    /// `key = value`, with a unit comment when `unit` is not empty.
    fn key(&mut self, key: &str, value: String, unit: &str) {
        self.out.push_str(&format!("{key} = {value}"));
        if !unit.is_empty() {
            self.out.push_str(&format!("    # {unit}"));
        }
        self.out.push('\n');
    }

    fn lattice(&mut self) {
        let l = &self.scene.lattice;
        self.table("lattice", "[lattice]");
        self.key("dim", l.dim.to_string(), "");
        self.key("spacing", number(l.spacing), "2R [m]");
        let extent: Vec<f64> = l.counts.iter().map(|&n| n as f64 * l.spacing).collect();
        self.key("extent", list(&extent, number), "[m]");
        if l.origin.iter().any(|&o| o != 0.0) {
            self.key("origin", list(&l.origin, number), "[m]");
        }
        match l.section {
            Section::PlaneStress { thickness } | Section::PlaneStrain { thickness } => {
                let plane = if matches!(l.section, Section::PlaneStress { .. }) {
                    "stress"
                } else {
                    "strain"
                };
                self.key("plane", format!("\"{plane}\""), "");
                self.key("thickness", number(thickness), "[m]");
            }
            Section::Solid => {}
        }
        match l.bonds {
            BondModel::Nlbm => {}
            BondModel::Classical => {
                self.key("bonds", "\"classical\"".into(), "normal bonds only");
            }
            BondModel::NlbmDilatation => self.key(
                "bonds",
                format!("\"{}\"", name_of(&BONDS, &l.bonds)),
                "a dilatation term above the Cauchy value",
            ),
        }
        if l.surface.is_some() {
            self.key(
                "surface",
                format!("\"{}\"", name_of(&SURFACES, &l.surface)),
                "free-surface correction",
            );
        }
    }

    fn material(&mut self) {
        let m = &self.scene.material;
        self.table("material", "[material]");
        self.key("youngs_modulus", number(m.elastic.youngs_modulus), "[Pa]");
        self.key("poisson_ratio", number(m.elastic.poisson_ratio), "");
        self.key("density", number(m.elastic.density), "[kg/m^3]");
        match m.failure {
            Some(FailureDef::FractureEnergy(gc)) => {
                self.key("fracture_energy", number(gc), "Gc [J/m^2]");
            }
            Some(FailureDef::CriticalEnergy(w0)) => {
                self.key("critical_energy", number(w0), "w0 [J/m^6]");
            }
            None => {}
        }
        if m.failure.is_some() && m.compression == Compression::Breaks {
            self.key("compression", "\"breaks\"".into(), "");
        }
        if let (Some(d), true) = (m.disorder, m.failure.is_some()) {
            self.key(
                "weibull_modulus",
                number(d.modulus),
                "strength disorder [-]",
            );
            self.key("disorder_seed", d.seed.to_string(), "");
        }
        if let (
            CrackPathDef::Tracked {
                radius,
                look_ahead,
                rule,
            },
            true,
        ) = (m.crack_path, m.failure.is_some())
        {
            self.key("crack_path", "\"tracked\"".into(), "");
            self.key("tracking_radius", number(radius), "[spacings]");
            self.key("look_ahead", number(look_ahead), "[spacings]");
            self.key("tracking_rule", format!("\"{}\"", rule.name()), "");
        }
    }

    fn remove(&mut self, i: usize, s: &ShapeDef) {
        self.table(&format!("remove[{i}]"), "[[remove]]");
        match s {
            ShapeDef::Ball { center, radius } => {
                let name = if self.scene.lattice.dim == 2 {
                    "circle"
                } else {
                    "sphere"
                };
                self.key("shape", format!("\"{name}\""), "");
                self.key("center", list(center, number), "[m]");
                self.key("radius", number(*radius), "[m]");
            }
            ShapeDef::Box { min, max } => {
                self.key("shape", "\"box\"".into(), "");
                self.key("min", list(min, number), "[m]");
                self.key("max", list(max, number), "[m]");
            }
            ShapeDef::Cylinder {
                axis,
                center,
                radius,
            } => {
                self.key("shape", "\"cylinder\"".into(), "");
                self.key("axis", format!("\"{}\"", AXES[*axis]), "");
                self.key("center", list(center, number), "[m]");
                self.key("radius", number(*radius), "[m]");
            }
            ShapeDef::HalfSpace { point, normal } => {
                self.key("shape", "\"half_space\"".into(), "");
                self.key("point", list(point, number), "on the plane [m]");
                self.key(
                    "normal",
                    list(normal, number),
                    "out of the kept material [-]",
                );
            }
        }
    }

    fn crack(&mut self, i: usize, c: &CrackDef) {
        self.table(&format!("crack[{i}]"), "[[crack]]");
        match c {
            CrackDef::Segment { start, end } => {
                self.key("shape", "\"segment\"".into(), "");
                self.key("start", list(start, number), "[m]");
                self.key("end", list(end, number), "[m]");
            }
            CrackDef::Parallelogram {
                corner,
                edge_a,
                edge_b,
            } => {
                self.key("shape", "\"parallelogram\"".into(), "");
                self.key("corner", list(corner, number), "[m]");
                self.key("edge_a", list(edge_a, number), "[m]");
                self.key("edge_b", list(edge_b, number), "[m]");
            }
        }
    }

    /// A `[[boundary]]`: prescribed components with a value (or neither a
    /// value nor a rate) under `displacement`, rates under `rate`, so that
    /// the reader rebuilds the same list (it takes `displacement` first).
    fn boundary(&mut self, i: usize, b: &BoundaryDef) {
        self.table(&format!("boundary[{i}]"), "[[boundary]]");
        self.key("select", select_text(&b.select, number), "");
        if !b.fix.is_empty() {
            let f: Vec<String> = b.fix.iter().map(|&c| format!("\"{}\"", AXES[c])).collect();
            self.key("fix", format!("[{}]", f.join(", ")), "");
        }
        let disp: Vec<(usize, f64)> = b
            .prescribe
            .iter()
            .filter(|p| p.1 != 0.0 || p.2 == 0.0)
            .map(|p| (p.0, p.1))
            .collect();
        let rate: Vec<(usize, f64)> = b
            .prescribe
            .iter()
            .filter(|p| p.2 != 0.0)
            .map(|p| (p.0, p.2))
            .collect();
        if !disp.is_empty() {
            self.key("displacement", components(&disp), "[m]");
        }
        if !rate.is_empty() {
            self.key("rate", components(&rate), "[m/increment]");
        }
        if let Some(t) = &b.traction {
            self.key("traction", list(t, number), "[Pa]");
        }
        if let Some(f) = &b.body_force {
            self.key("body_force", list(f, number), "[N/m^3]");
        }
    }

    fn unbreakable(&mut self, i: usize, z: &SelectDef) {
        self.table(&format!("unbreakable[{i}]"), "[[unbreakable]]");
        self.key("select", select_text(z, number), "");
    }

    /// `[solver]`: the method's keys; ADR's beyond tolerance and step
    /// limit only where they differ from the reader's defaults.
    fn solver(&mut self) {
        let s = self.scene;
        self.table("solver", "[solver]");
        if let Some(p) = &s.statics {
            self.key("method", "\"static\"".into(), "");
            self.key("krylov", format!("\"{}\"", name_of(&KRYLOV, &p.method)), "");
            let pre = name_of(&PRECONDITIONERS, &p.preconditioner);
            self.key("preconditioner", format!("\"{pre}\""), "");
            self.key("form", format!("\"{}\"", name_of(&FORMS, &p.form)), "");
            self.key("tolerance", number(p.tolerance), "Krylov residual [-]");
            self.key("max_iterations", p.max_iterations.to_string(), "");
            return;
        }
        let p = &s.solver;
        let d = if s.loading.is_some() {
            nlbm_core::solver::loading::loading_adr()
        } else {
            AdrParams::default()
        };
        self.key("tolerance", number(p.tolerance), "relative residual [-]");
        self.key("max_steps", p.max_steps.to_string(), "");
        for (key, v, dv) in [
            ("damping_cap", p.damping_cap, d.damping_cap),
            ("density_safety", p.density_safety, d.density_safety),
            ("divergence_limit", p.divergence_limit, d.divergence_limit),
        ] {
            if v != dv {
                self.key(key, number(v), "");
            }
        }
    }

    fn loading(&mut self, l: &LoadingDef) {
        self.table("loading", "[loading]");
        self.key(
            "scheme",
            format!("\"{}\"", name_of(&SCHEMES, &l.scheme)),
            "",
        );
        self.key("increments", l.increments.to_string(), "");
        self.key("drop_fraction", number(l.drop_fraction), "");
        self.key("record_every", l.record_every.to_string(), "");
        if let Some(f) = l.preload_fraction {
            self.key("preload_fraction", number(f), "");
        }
        if l.scheme == nlbm_core::solver::loading::Scheme::Events {
            self.key("group_tolerance", number(l.group_tolerance), "[-]");
            let a = name_of(&AVALANCHES, &l.avalanche);
            self.key("avalanche", format!("\"{a}\""), "");
        }
    }

    /// `[output]`, only the keys that differ from the defaults (none: no
    /// table, so that a user can append one).
    fn output(&mut self) {
        let o = &self.scene.output;
        let d = OutputDef::default();
        if *o == d {
            return;
        }
        self.table("output", "[output]");
        if o.fields != d.fields {
            let names: Vec<String> = o
                .fields
                .iter()
                .map(|f| {
                    format!(
                        "\"{}\"",
                        match f {
                            Field::Displacement => "displacement",
                            Field::Damage => "damage",
                            Field::Strain => "strain",
                            Field::Stress => "stress",
                        }
                    )
                })
                .collect();
            self.key("fields", format!("[{}]", names.join(", ")), "");
        }
        if !o.vtk {
            self.key("vtk", "false".into(), "");
        }
        if o.checkpoint_every != 0 {
            self.key("checkpoint_every", o.checkpoint_every.to_string(), "");
        }
        if let Some(m) = o.checkpoint_minutes {
            self.key("checkpoint_minutes", number(m), "[min]");
        }
        if o.series_every != 0 {
            self.key("series_every", o.series_every.to_string(), "");
        }
    }
}

impl Scene {
    /// The scene as TOML text, which [`Scene::parse`] reads back to this
    /// scene's [`Scene::description`] (numbers as [`typed`] writes them:
    /// a scene whose numbers are typed reads back exactly), with the
    /// scene's [`Scene::comments`] above its tables and the unit of every
    /// value beside it.
    pub fn to_toml(&self) -> String {
        let mut t = Text {
            scene: self,
            out: String::new(),
        };
        if let Some(c) = self.comments.get("") {
            for line in c.lines() {
                t.out.push_str(&format!("# {line}\n"));
            }
        }
        t.lattice();
        t.material();
        for (i, s) in self.remove.iter().enumerate() {
            t.remove(i, s);
        }
        for (i, c) in self.cracks.iter().enumerate() {
            t.crack(i, c);
        }
        for (i, b) in self.boundary.iter().enumerate() {
            t.boundary(i, b);
        }
        for (i, z) in self.unbreakable.iter().enumerate() {
            t.unbreakable(i, z);
        }
        t.solver();
        if let Some(l) = &self.loading {
            t.loading(l);
        }
        t.output();
        // the head comment starts the file; a scene without one starts
        // with its first table
        match t.out.strip_prefix('\n') {
            Some(rest) => rest.to_string(),
            None => t.out,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_values_drop_the_noise_of_arithmetic_only() {
        assert_eq!(typed(0.1 + 0.2), 0.3);
        assert_eq!(typed(3.0 * 0.1), 0.3);
        assert_eq!(typed(36420.00000000001), 36420.0);
        // values of their own stay exact
        assert_eq!(typed(0.1 / 24.0), 0.1 / 24.0);
        assert_eq!(
            typed(1.7e-9 * std::f64::consts::FRAC_1_SQRT_2),
            1.7e-9 * std::f64::consts::FRAC_1_SQRT_2
        );
        assert_eq!(typed(-2e-6), -2e-6);
        assert_eq!(typed(0.0), 0.0);
        assert_eq!(number(69e9), "6.9e10");
        assert_eq!(number(2e-6), "2e-6");
        assert_eq!(number(0.04), "0.04");
        assert_eq!(number(2700.0), "2700.0");
        assert_eq!(number(3.0 * 0.1), "0.3");
    }
}

//! From TOML text to a checked [`Scene`]: the spanned document of the
//! `toml` crate is walked table by table, so that every message can name
//! the line and the key path.

use super::error::suggest;
use super::keys::{doc, keys_of, scene_key};
use super::*;
use nlbm_core::failure::disorder::{Disorder, MIN_WEIBULL_MODULUS};
use nlbm_core::failure::tracking::{self, Tracking};
use nlbm_core::invalid::{InvalidParameter, Parameter};
use nlbm_core::solver::loading::loading_adr;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{Method, Preconditioner, StaticParams};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

type V<'i> = Spanned<DeValue<'i>>;

struct Reader<'s> {
    file: &'s str,
    src: &'s str,
    lines: BTreeMap<String, usize>,
}

/// A table with its key path and line.
struct Tab<'a, 'i> {
    t: &'a DeTable<'i>,
    path: String,
    line: usize,
}

type R<T> = Result<T, SceneError>;

impl<'s> Reader<'s> {
    fn line(&self, span: std::ops::Range<usize>) -> usize {
        let end = span.start.min(self.src.len());
        // spans from the parser fall on char boundaries; be safe anyway
        self.src
            .as_bytes()
            .iter()
            .take(end)
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    fn err(&self, line: usize, key: &str, problem: Problem) -> SceneError {
        SceneError {
            file: self.file.to_string(),
            loc: Loc {
                line,
                key: key.to_string(),
            },
            problem: Box::new(problem),
        }
    }

    fn wrong(&self, v: &V, key: &str, expected: &str) -> SceneError {
        self.err(
            self.line(v.span()),
            key,
            Problem::WrongType {
                found: v.get_ref().type_str().to_string(),
                expected: expected.to_string(),
            },
        )
    }

    fn range(&self, v: &V, key: &str, value: String, allowed: String) -> SceneError {
        self.err(
            self.line(v.span()),
            key,
            Problem::OutOfRange { value, allowed },
        )
    }

    /// Unknown keys of `tab`, with a suggestion; records the line of each key.
    fn keys(&mut self, tab: &Tab, allowed: &[&str]) -> R<()> {
        self.lines.insert(tab.path.clone(), tab.line);
        for (k, v) in tab.t.iter() {
            let name: &str = k.get_ref();
            let path = join(&tab.path, name);
            let line = self.line(k.span());
            if !allowed.contains(&name) {
                return Err(self.err(
                    line,
                    &path,
                    Problem::UnknownKey {
                        suggestion: suggest(name, allowed),
                        allowed: allowed.join(", "),
                    },
                ));
            }
            let _ = v;
            self.lines.insert(path, line);
        }
        Ok(())
    }

    fn num(&self, v: &V, key: &str, unit: &str) -> R<f64> {
        let x = match v.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
                .map(|x| x as f64)
                .map_err(|_| {
                    self.range(
                        v,
                        key,
                        i.to_string(),
                        "an integer that fits in 64 bits".into(),
                    )
                })?,
            DeValue::Float(f) => {
                let s = f.as_str();
                let x: f64 = s
                    .replace('_', "")
                    .parse()
                    .map_err(|_| self.range(v, key, s.to_string(), format!("a number [{unit}]")))?;
                if !x.is_finite() {
                    return Err(self.err(
                        self.line(v.span()),
                        key,
                        Problem::NotFinite {
                            value: s.to_string(),
                        },
                    ));
                }
                x
            }
            _ => return Err(self.wrong(v, key, &format!("a number [{unit}]"))),
        };
        Ok(x)
    }

    fn count(&self, v: &V, key: &str, min: u64) -> R<usize> {
        match v.get_ref() {
            DeValue::Integer(i) => match u64::from_str_radix(i.as_str(), i.radix()) {
                Ok(x) if x >= min && x <= u32::MAX as u64 => Ok(x as usize),
                _ => Err(self.range(
                    v,
                    key,
                    i.to_string(),
                    format!("a whole number from {min} to {}", u32::MAX),
                )),
            },
            _ => Err(self.wrong(v, key, &format!("a whole number >= {min}"))),
        }
    }

    fn vec(&self, v: &V, key: &str, n: usize, unit: &str) -> R<Vec<f64>> {
        let what = format!("an array of {n} numbers [{unit}]");
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.wrong(v, key, &what));
        };
        if a.len() != n {
            return Err(self.range(v, key, format!("of {} entries", a.len()), what));
        }
        a.iter()
            .enumerate()
            .map(|(i, x)| self.num(x, &format!("{key}[{i}]"), unit))
            .collect()
    }

    fn choice<'c>(&self, v: &V, key: &str, choices: &[&'c str]) -> R<&'c str> {
        let what = format!("one of {}", quoted(choices));
        let DeValue::String(s) = v.get_ref() else {
            return Err(self.wrong(v, key, &format!("a string, {what}")));
        };
        match choices.iter().find(|c| **c == s.as_ref()) {
            Some(c) => Ok(c),
            None => {
                let hint = suggest(s, choices)
                    .map(|c| format!(" (did you mean \"{c}\"?)"))
                    .unwrap_or_default();
                Err(self.range(v, key, format!("\"{s}\"{hint}"), what))
            }
        }
    }

    /// One of the names of `table` (a table of [`super`]: `SCHEMES`,
    /// `KRYLOV`, ...), as the value it names.
    fn named<T: Copy>(&self, v: &V, key: &str, table: &[(&'static str, T)]) -> R<T> {
        let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
        let c = self.choice(v, key, &names)?;
        Ok(table
            .iter()
            .find(|(n, _)| *n == c)
            .map_or(table[0].1, |(_, t)| *t))
    }

    fn boolean(&self, v: &V, key: &str) -> R<bool> {
        match v.get_ref() {
            DeValue::Boolean(b) => Ok(*b),
            _ => Err(self.wrong(v, key, "true or false")),
        }
    }

    fn table<'a, 'i>(&self, v: &'a V<'i>, key: &str) -> R<Tab<'a, 'i>> {
        match v.get_ref() {
            DeValue::Table(t) => Ok(Tab {
                t,
                path: key.to_string(),
                line: self.line(v.span()),
            }),
            _ => Err(self.wrong(v, key, "a table")),
        }
    }

    fn tables<'a, 'i>(&self, v: &'a V<'i>, key: &str) -> R<Vec<Tab<'a, 'i>>> {
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.wrong(v, key, &format!("an array of tables ([[{key}]])")));
        };
        a.iter()
            .enumerate()
            .map(|(i, x)| self.table(x, &format!("{key}[{i}]")))
            .collect()
    }

    /// Every table of the array of tables `key` of `root` (none when
    /// absent), read by `read`.
    fn each<T>(
        &mut self,
        root: &Tab,
        key: &str,
        mut read: impl FnMut(&mut Self, &Tab) -> R<T>,
    ) -> R<Vec<T>> {
        let mut out = Vec::new();
        if let Some(v) = root.get(key) {
            for t in self.tables(v, key)? {
                out.push(read(self, &t)?);
            }
        }
        Ok(out)
    }

    fn missing(&self, tab: &Tab, key: &str, expected: &str) -> SceneError {
        self.err(
            tab.line,
            &join(&tab.path, key),
            Problem::Missing {
                expected: expected.to_string(),
            },
        )
    }

    fn positive(&self, v: &V, key: &str, unit: &str) -> R<f64> {
        let x = self.num(v, key, unit)?;
        // the core's own wording, so that the message is the library's
        if !(x.is_finite() && x > 0.0) {
            return Err(self.range(v, key, fmt_num(x), InvalidParameter::positive_range(unit)));
        }
        Ok(x)
    }
}

impl<'a, 'i> Tab<'a, 'i> {
    fn get(&self, key: &str) -> Option<&'a V<'i>> {
        self.t
            .iter()
            .find(|(k, _)| {
                let s: &str = k.get_ref();
                s == key
            })
            .map(|(_, v)| v)
    }

    fn key(&self, key: &str) -> String {
        join(&self.path, key)
    }

    /// The unit of `key` in this table ([`super::KEYS`]; empty for a key
    /// the table does not list).
    fn unit(&self, key: &str) -> &'static str {
        self.doc(key).map_or("", |d| d.unit)
    }

    /// The allowed range of `key` in this table, in words ([`super::KEYS`]).
    fn range(&self, key: &str) -> String {
        self.doc(key).map_or(String::new(), |d| d.range.to_string())
    }

    /// What a missing `key` of this table must be: its help and unit
    /// ([`super::KEYS`]).
    fn required(&self, key: &str) -> String {
        self.doc(key)
            .map_or(String::new(), |d| format!("{} [{}]", d.help, d.unit))
    }

    fn doc(&self, key: &str) -> Option<&'static super::KeyDoc> {
        // `boundary[2]` is a `boundary` table
        let table = self.path.split('[').next().unwrap_or_default();
        doc(table, key)
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// `"a", "b" or "c"`.
fn quoted_or(choices: &[&str]) -> String {
    let q: Vec<String> = choices.iter().map(|c| format!("\"{c}\"")).collect();
    match q.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

fn quoted(choices: &[&str]) -> String {
    choices
        .iter()
        .map(|c| format!("\"{c}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(crate) fn fmt_num(x: f64) -> String {
    format!("{x:e}")
}

const AXES: [&str; 3] = ["x", "y", "z"];

pub(crate) fn parse(file: &str, text: &str) -> R<Scene> {
    let mut r = Reader {
        file,
        src: text,
        lines: BTreeMap::new(),
    };
    let doc = DeTable::parse(text).map_err(|e| {
        let line = e.span().map(|s| r.line(s)).unwrap_or(0);
        r.err(
            line,
            "",
            Problem::Syntax(e.message().trim().replace('\n', " ")),
        )
    })?;
    let root = Tab {
        t: doc.get_ref(),
        path: String::new(),
        line: 1,
    };
    r.keys(
        &root,
        &[
            "lattice",
            "material",
            "remove",
            "crack",
            "boundary",
            "unbreakable",
            "solver",
            "loading",
            "output",
        ],
    )?;
    let lattice = {
        let v = root
            .get("lattice")
            .ok_or_else(|| r.missing(&root, "lattice", "a [lattice] table"))?;
        let t = r.table(v, "lattice")?;
        read_lattice(&mut r, &t)?
    };
    let d = lattice.dim;
    let material = {
        let v = root
            .get("material")
            .ok_or_else(|| r.missing(&root, "material", "a [material] table"))?;
        let t = r.table(v, "material")?;
        read_material(&mut r, &t)?
    };
    let remove = r.each(&root, "remove", |r, t| read_shape(r, t, d))?;
    let cracks = r.each(&root, "crack", |r, t| read_crack(r, t, d))?;
    let boundary = r.each(&root, "boundary", |r, t| read_boundary(r, t, d))?;
    let fractures = material.failure.is_some();
    let unbreakable = r.each(&root, "unbreakable", |r, t| {
        read_unbreakable(r, t, d, fractures)
    })?;
    let loaded = boundary
        .iter()
        .any(|b| b.prescribe.iter().any(|p| p.2 != 0.0));
    let loading = read_schedule(&mut r, &root, loaded, fractures)?;
    let defaults = if loading.is_some() {
        loading_adr()
    } else {
        AdrParams::default()
    };
    let scheme = loading.as_ref().map(|l| l.scheme);
    let events = scheme == Some(Scheme::Events);
    if let CrackPathDef::Tracked { .. } = material.crack_path {
        // tracking is a rule of the event scheme's exact scan, built for
        // 2D tips; the value's line is the material table's
        let t = r.table(root.get("material").expect("read above"), "material")?;
        let v = t.get("crack_path").expect("tracked only when given");
        if d != 2 || !events {
            return Err(r.range(
                v,
                &t.key("crack_path"),
                format!(
                    "\"tracked\" in {d}D with scheme = {}",
                    scheme.map_or("none".to_string(), |s| format!(
                        "\"{}\"",
                        name_of(&SCHEMES, &s)
                    ))
                ),
                "\"tracked\" only in 2D with [loading] scheme = \"event_driven\" (a 3D \
                 crack front is not tracked): use \"lattice\""
                    .into(),
            ));
        }
    }
    let (solver, statics) = match root.get("solver") {
        Some(v) => {
            let t = r.table(v, "solver")?;
            let breaks = material.failure.is_some() || loading.is_some();
            read_solver(&mut r, &t, defaults, breaks, scheme)?
        }
        // the event scheme's solves are static ones
        None if events => (defaults, Some(EventParams::default().solver)),
        None => (defaults, None),
    };
    let output = match root.get("output") {
        Some(v) => {
            let t = r.table(v, "output")?;
            read_output(&mut r, &t, loading.is_some())?
        }
        None => OutputDef::default(),
    };
    Ok(Scene {
        file: file.to_string(),
        source: text.to_string(),
        comments: BTreeMap::new(),
        lattice,
        material,
        remove,
        cracks,
        boundary,
        unbreakable,
        solver,
        statics,
        loading,
        output,
        lines: r.lines,
    })
}

/// `[loading]`: present exactly when a boundary is `loaded` (has a rate).
fn read_schedule(
    r: &mut Reader,
    root: &Tab,
    loaded: bool,
    fractures: bool,
) -> R<Option<LoadingDef>> {
    match (root.get("loading"), loaded) {
        (Some(v), true) => {
            let t = r.table(v, "loading")?;
            Ok(Some(read_loading(r, &t, fractures)?))
        }
        (Some(v), false) => Err(r.err(
            r.line(v.span()),
            "loading",
            Problem::OutOfRange {
                value: "a [loading] table".into(),
                allowed: "[loading] only when a [[boundary]] has a nonzero `rate` \
                          [m/increment] to drive; remove it for a static scene"
                    .into(),
            },
        )),
        (None, true) => Err(r.missing(
            root,
            "loading",
            "a [loading] table (scheme, increments): a [[boundary]] has a `rate`",
        )),
        (None, false) => Ok(None),
    }
}

fn read_lattice(r: &mut Reader, t: &Tab) -> R<LatticeDef> {
    r.keys(t, &keys_of("lattice"))?;
    let req = |k: &str, what: &str| t.get(k).ok_or_else(|| r.missing(t, k, what));
    let dv = req("dim", &t.range("dim"))?;
    let dim = r.count(dv, &t.key("dim"), 2)?;
    if dim != 2 && dim != 3 {
        return Err(r.range(dv, &t.key("dim"), dim.to_string(), t.range("dim")));
    }
    let sv = req("spacing", &t.required("spacing"))?;
    let spacing = r.positive(sv, &t.key("spacing"), t.unit("spacing"))?;
    let ev = req("extent", &format!("the body size, {dim} numbers [m]"))?;
    let extent = r.vec(ev, &t.key("extent"), dim, t.unit("extent"))?;
    let mut counts = Vec::with_capacity(dim);
    for (a, &e) in extent.iter().enumerate() {
        let key = format!("{}[{a}]", t.key("extent"));
        let n = e / spacing;
        if n < 2.0 - 1e-9 {
            return Err(r.range(
                ev,
                &key,
                format!("{} m", fmt_num(e)),
                format!(
                    "at least two spacings, >= {} m (spacing {} m)",
                    fmt_num(2.0 * spacing),
                    fmt_num(spacing)
                ),
            ));
        }
        let k = n.round();
        if (n - k).abs() > 1e-6 || k > 1e15 {
            return Err(r.range(
                ev,
                &key,
                format!("{} m = {n:.4} spacings", fmt_num(e)),
                format!(
                    "a whole number of spacings (particles sit at cell centres): {} m or {} m",
                    fmt_num(n.floor() * spacing),
                    fmt_num(n.ceil() * spacing)
                ),
            ));
        }
        counts.push(k as usize);
    }
    let origin = match t.get("origin") {
        Some(v) => r.vec(v, &t.key("origin"), dim, t.unit("origin"))?,
        None => vec![0.0; dim],
    };
    let section = if dim == 3 {
        for k in ["plane", "thickness"] {
            if let Some(v) = t.get(k) {
                return Err(r.range(
                    v,
                    &t.key(k),
                    "given".into(),
                    "only for dim = 2 (a 3D lattice is a solid)".into(),
                ));
            }
        }
        Section::Solid
    } else {
        let pv = req("plane", "\"stress\" or \"strain\" (2D)")?;
        let plane = r.choice(pv, &t.key("plane"), &["stress", "strain"])?;
        let hv = req("thickness", "the plate thickness [m] (2D)")?;
        let thickness = r.positive(hv, &t.key("thickness"), t.unit("thickness"))?;
        if plane == "stress" {
            Section::PlaneStress { thickness }
        } else {
            Section::PlaneStrain { thickness }
        }
    };
    let bonds = match t.get("bonds") {
        Some(v) => r.named(v, &t.key("bonds"), &BONDS)?,
        None => BondModel::Nlbm,
    };
    let surface = match t.get("surface") {
        Some(v) => r.named(v, &t.key("surface"), &SURFACES)?,
        None => None,
    };
    Ok(LatticeDef {
        dim,
        spacing,
        counts,
        origin,
        section,
        bonds,
        surface,
    })
}

fn read_material(r: &mut Reader, t: &Tab) -> R<MaterialDef> {
    r.keys(t, &keys_of("material"))?;
    let req = |k: &str, what: &str| t.get(k).ok_or_else(|| r.missing(t, k, what));
    let e = r.positive(
        req("youngs_modulus", &t.required("youngs_modulus"))?,
        &t.key("youngs_modulus"),
        t.unit("youngs_modulus"),
    )?;
    // nu's range depends on dimension, plane and form: checked at build
    // time by the stability module, with its reason
    let nu = r.num(
        req("poisson_ratio", &t.required("poisson_ratio"))?,
        &t.key("poisson_ratio"),
        t.unit("poisson_ratio"),
    )?;
    let rho = r.positive(
        req("density", &t.required("density"))?,
        &t.key("density"),
        t.unit("density"),
    )?;
    let failure = match (t.get("fracture_energy"), t.get("critical_energy")) {
        (Some(_), Some(v)) => {
            return Err(r.range(
                v,
                &t.key("critical_energy"),
                "given with fracture_energy".into(),
                "either fracture_energy (Gc [J/m^2]) or critical_energy (w0 [J/m^6]), not both"
                    .into(),
            ))
        }
        (Some(v), None) => Some(FailureDef::FractureEnergy(r.positive(
            v,
            &t.key("fracture_energy"),
            t.unit("fracture_energy"),
        )?)),
        (None, Some(v)) => Some(FailureDef::CriticalEnergy(r.positive(
            v,
            &t.key("critical_energy"),
            t.unit("critical_energy"),
        )?)),
        (None, None) => None,
    };
    let compression = match t.get("compression") {
        Some(v) => {
            let c = r.choice(v, &t.key("compression"), &["holds", "breaks"])?;
            if failure.is_none() {
                return Err(r.range(
                    v,
                    &t.key("compression"),
                    format!("\"{c}\""),
                    "only with fracture_energy or critical_energy (an elastic scene has no \
                     failure)"
                        .into(),
                ));
            }
            if c == "breaks" {
                Compression::Breaks
            } else {
                Compression::Holds
            }
        }
        None => Compression::Holds,
    };
    let disorder = read_disorder(r, t, failure.is_some())?;
    let crack_path = read_crack_path(r, t, failure.is_some())?;
    Ok(MaterialDef {
        elastic: Elastic {
            youngs_modulus: e,
            poisson_ratio: nu,
            density: rho,
        },
        failure,
        compression,
        disorder,
        crack_path,
    })
}

/// `crack_path` of `[material]` and the tracking keys, which need it.
fn read_crack_path(r: &mut Reader, t: &Tab, fractures: bool) -> R<CrackPathDef> {
    const PARAMS: [&str; 3] = ["tracking_radius", "look_ahead", "tracking_rule"];
    let tracked = match t.get("crack_path") {
        None => false,
        Some(v) => {
            let c = r.choice(v, &t.key("crack_path"), &["lattice", "tracked"])?;
            if c == "tracked" && !fractures {
                return Err(r.range(
                    v,
                    &t.key("crack_path"),
                    "\"tracked\"".into(),
                    "only with fracture_energy or critical_energy (an elastic scene has no \
                     cracks)"
                        .into(),
                ));
            }
            c == "tracked"
        }
    };
    if !tracked {
        if let Some((k, v)) = PARAMS.iter().find_map(|k| t.get(k).map(|v| (*k, v))) {
            return Err(r.range(
                v,
                &t.key(k),
                format!("{k} without tracking"),
                "only with crack_path = \"tracked\"".into(),
            ));
        }
        return Ok(CrackPathDef::Lattice);
    }
    let Tracking {
        radius, look_ahead, ..
    } = Tracking::new(Vec::new());
    let radius = match t.get("tracking_radius") {
        None => radius,
        Some(v) => {
            let x = r.num(v, &t.key("tracking_radius"), t.unit("tracking_radius"))?;
            if !(x.is_finite() && x >= tracking::MIN_RADIUS) {
                return Err(r.range(
                    v,
                    &t.key("tracking_radius"),
                    fmt_num(x),
                    t.range("tracking_radius"),
                ));
            }
            x
        }
    };
    let look_ahead = match t.get("look_ahead") {
        None => look_ahead,
        Some(v) => {
            let x = r.num(v, &t.key("look_ahead"), t.unit("look_ahead"))?;
            let (lo, hi) = tracking::LOOK_AHEAD_RANGE;
            if !(x >= lo && x <= hi) {
                return Err(r.range(v, &t.key("look_ahead"), fmt_num(x), t.range("look_ahead")));
            }
            x
        }
    };
    let rule = match t.get("tracking_rule") {
        None => TrackingRuleDef::PrincipalStress,
        Some(v) => {
            let rules = [
                TrackingRuleDef::PrincipalStress,
                TrackingRuleDef::MaxTangentialStress,
                TrackingRuleDef::StressIntensity,
            ];
            let names = rules.map(TrackingRuleDef::name);
            let c = r.choice(v, &t.key("tracking_rule"), &names)?;
            rules[names.iter().position(|n| *n == c).unwrap_or(0)]
        }
    };
    Ok(CrackPathDef::Tracked {
        radius,
        look_ahead,
        rule,
    })
}

/// `weibull_modulus` and `disorder_seed` of `[material]`: both or neither,
/// only with a failure criterion.
fn read_disorder(r: &mut Reader, t: &Tab, fractures: bool) -> R<Option<Disorder>> {
    let (m, s) = match (t.get("weibull_modulus"), t.get("disorder_seed")) {
        (None, None) => return Ok(None),
        (Some(v), None) | (None, Some(v)) => {
            let (given, missing) = if t.get("weibull_modulus").is_some() {
                ("weibull_modulus", "disorder_seed")
            } else {
                ("disorder_seed", "weibull_modulus")
            };
            return Err(r.range(
                v,
                &t.key(given),
                format!("given without {missing}"),
                "weibull_modulus and disorder_seed together (the seed makes the run \
                 repeatable)"
                    .into(),
            ));
        }
        (Some(m), Some(s)) => (m, s),
    };
    if !fractures {
        return Err(r.range(
            m,
            &t.key("weibull_modulus"),
            "a strength disorder".into(),
            "only with fracture_energy or critical_energy (an elastic scene has no failure)".into(),
        ));
    }
    let modulus = r.num(m, &t.key("weibull_modulus"), t.unit("weibull_modulus"))?;
    if !(modulus.is_finite() && modulus >= MIN_WEIBULL_MODULUS) {
        return Err(r.range(
            m,
            &t.key("weibull_modulus"),
            fmt_num(modulus),
            format!(
                "a number >= {MIN_WEIBULL_MODULUS} [-] (below it the weakest bonds break under \
                 round-off loads)"
            ),
        ));
    }
    let seed = r.count(s, &t.key("disorder_seed"), 0)? as u64;
    Ok(Some(Disorder { modulus, seed }))
}

fn read_shape(r: &mut Reader, t: &Tab, d: usize) -> R<ShapeDef> {
    let shapes: &[&str] = if d == 2 {
        &["circle", "box", "half_space"]
    } else {
        &["sphere", "box", "cylinder", "half_space"]
    };
    let sv = t
        .get("shape")
        .ok_or_else(|| r.missing(t, "shape", &quoted_or(shapes)))?;
    let shape = r.choice(sv, &t.key("shape"), shapes)?;
    let allowed: &[&str] = match shape {
        "box" => &["shape", "min", "max"],
        "cylinder" => &["shape", "axis", "center", "radius"],
        "half_space" => &["shape", "point", "normal"],
        _ => &["shape", "center", "radius"],
    };
    r.keys(t, allowed)?;
    let get = |k: &str, what: &str| t.get(k).ok_or_else(|| r.missing(t, k, what));
    let vecd =
        |k: &str| -> R<Vec<f64>> { r.vec(get(k, &format!("{d} numbers [m]"))?, &t.key(k), d, "m") };
    Ok(match shape {
        "box" => {
            let (min, max) = (vecd("min")?, vecd("max")?);
            if let Some(a) = (0..d).find(|&a| min[a] > max[a]) {
                return Err(r.range(
                    get("max", "")?,
                    &t.key("max"),
                    format!(
                        "max[{a}] = {} m < min[{a}] = {} m",
                        fmt_num(max[a]),
                        fmt_num(min[a])
                    ),
                    "max >= min on every axis".into(),
                ));
            }
            ShapeDef::Box { min, max }
        }
        "half_space" => {
            let point = vecd("point")?;
            let nv = get(
                "normal",
                &format!("{d} numbers [-] (the direction out of the kept material)"),
            )?;
            let normal = r.vec(nv, &t.key("normal"), d, "-")?;
            if let Err((value, allowed)) = check_normal(&normal, d) {
                return Err(r.range(nv, &t.key("normal"), value, allowed));
            }
            ShapeDef::HalfSpace { point, normal }
        }
        _ => {
            let center = vecd("center")?;
            let radius = r.positive(get("radius", "the radius [m]")?, &t.key("radius"), "m")?;
            if shape == "cylinder" {
                let av = get("axis", "\"x\", \"y\" or \"z\"")?;
                let a = r.choice(av, &t.key("axis"), &AXES)?;
                let axis = AXES.iter().position(|x| *x == a).unwrap_or(0);
                ShapeDef::Cylinder {
                    axis,
                    center,
                    radius,
                }
            } else {
                ShapeDef::Ball { center, radius }
            }
        }
    })
}

fn read_crack(r: &mut Reader, t: &Tab, d: usize) -> R<CrackDef> {
    let (name, keys): (&str, &[&str]) = if d == 2 {
        ("segment", &["shape", "start", "end"])
    } else {
        ("parallelogram", &["shape", "corner", "edge_a", "edge_b"])
    };
    let sv = t
        .get("shape")
        .ok_or_else(|| r.missing(t, "shape", &format!("\"{name}\" in {d}D")))?;
    r.choice(sv, &t.key("shape"), &[name])?;
    r.keys(t, keys)?;
    let vecd = |k: &str| -> R<Vec<f64>> {
        let v = t
            .get(k)
            .ok_or_else(|| r.missing(t, k, &format!("{d} numbers [m]")))?;
        r.vec(v, &t.key(k), d, "m")
    };
    Ok(if d == 2 {
        CrackDef::Segment {
            start: vecd("start")?,
            end: vecd("end")?,
        }
    } else {
        CrackDef::Parallelogram {
            corner: vecd("corner")?,
            edge_a: vecd("edge_a")?,
            edge_b: vecd("edge_b")?,
        }
    })
}

fn read_components(r: &Reader, v: &V, key: &str, d: usize, unit: &str) -> R<Vec<(usize, f64)>> {
    let t = r.table(v, key)?;
    let mut out = Vec::new();
    for (k, x) in t.t.iter() {
        let name: &str = k.get_ref();
        let path = join(key, name);
        let Some(c) = AXES[..d].iter().position(|a| *a == name) else {
            return Err(r.err(
                r.line(k.span()),
                &path,
                Problem::UnknownKey {
                    suggestion: None,
                    allowed: AXES[..d].join(", "),
                },
            ));
        };
        out.push((c, r.num(x, &path, unit)?));
    }
    Ok(out)
}

/// `fix`: component names, each at most once.
fn read_fix(r: &Reader, v: &V, key: &str, d: usize) -> R<Vec<usize>> {
    let what = format!("an array of component names, from {}", quoted(&AXES[..d]));
    let DeValue::Array(a) = v.get_ref() else {
        return Err(r.wrong(v, key, &what));
    };
    let mut fix = Vec::new();
    for (i, x) in a.iter().enumerate() {
        let key = format!("{key}[{i}]");
        let c = r.choice(x, &key, &AXES[..d])?;
        let c = AXES.iter().position(|a| *a == c).unwrap_or(0);
        if fix.contains(&c) {
            return Err(r.err(
                r.line(x.span()),
                &key,
                Problem::Conflict {
                    detail: format!("component `{}` is listed twice", AXES[c]),
                },
            ));
        }
        fix.push(c);
    }
    Ok(fix)
}

fn read_boundary(r: &mut Reader, t: &Tab, d: usize) -> R<BoundaryDef> {
    r.keys(t, &keys_of("boundary"))?;
    let sv = t
        .get("select")
        .ok_or_else(|| r.missing(t, "select", SELECTIONS))?;
    let select = read_select(r, sv, &t.key("select"), d)?;
    let fix = match t.get("fix") {
        Some(v) => read_fix(r, v, &t.key("fix"), d)?,
        None => Vec::new(),
    };
    let disp = match t.get("displacement") {
        Some(v) => read_components(r, v, &t.key("displacement"), d, t.unit("displacement"))?,
        None => Vec::new(),
    };
    let rate = match t.get("rate") {
        Some(v) => read_components(r, v, &t.key("rate"), d, t.unit("rate"))?,
        None => Vec::new(),
    };
    let mut prescribe: Vec<(usize, f64, f64)> = Vec::new();
    for &(c, x) in &disp {
        prescribe.push((c, x, 0.0));
    }
    for &(c, x) in &rate {
        match prescribe.iter_mut().find(|p| p.0 == c) {
            Some(p) => p.2 = x,
            None => prescribe.push((c, 0.0, x)),
        }
    }
    for p in &prescribe {
        if fix.contains(&p.0) {
            let which = if disp.iter().any(|x| x.0 == p.0) {
                "displacement"
            } else {
                "rate"
            };
            let key = format!("{}.{}", t.key(which), AXES[p.0]);
            return Err(r.err(
                r.lines.get(&t.key(which)).copied().unwrap_or(t.line),
                &key,
                Problem::Conflict {
                    detail: format!(
                        "component `{}` is both in `fix` and in `{which}`",
                        AXES[p.0]
                    ),
                },
            ));
        }
    }
    let traction = match t.get("traction") {
        Some(v) => {
            if !matches!(select, SelectDef::Face { .. }) {
                return Err(r.range(
                    v,
                    &t.key("traction"),
                    "a traction on a non-face selection".into(),
                    "traction with select = { face = \"...\" } only; use body_force [N/m^3] \
                     for other selections"
                        .into(),
                ));
            }
            Some(r.vec(v, &t.key("traction"), d, t.unit("traction"))?)
        }
        None => None,
    };
    let body_force = match t.get("body_force") {
        Some(v) => Some(r.vec(v, &t.key("body_force"), d, t.unit("body_force"))?),
        None => None,
    };
    if fix.is_empty() && prescribe.is_empty() && traction.is_none() && body_force.is_none() {
        return Err(r.missing(
            t,
            "fix",
            "at least one of fix, displacement, rate, traction, body_force",
        ));
    }
    Ok(BoundaryDef {
        select,
        fix,
        prescribe,
        traction,
        body_force,
    })
}

/// The selections a `select` takes, for messages.
const SELECTIONS: &str = "{ face = \"x_min\" }, { min = [..], max = [..] }, \
                          { center = [..], radius = .. }, { nearest = [..] } or { all = true }";

fn read_unbreakable(r: &mut Reader, t: &Tab, d: usize, fractures: bool) -> R<SelectDef> {
    r.keys(t, &["select"])?;
    if !fractures {
        return Err(r.err(
            t.line,
            &t.path,
            Problem::OutOfRange {
                value: "an [[unbreakable]] zone".into(),
                allowed: "[[unbreakable]] only with fracture_energy or critical_energy in \
                          [material] (an elastic scene breaks no bond); remove it"
                    .into(),
            },
        ));
    }
    let sv = t
        .get("select")
        .ok_or_else(|| r.missing(t, "select", SELECTIONS))?;
    read_select(r, sv, &t.key("select"), d)
}

fn read_select(r: &mut Reader, v: &V, key: &str, d: usize) -> R<SelectDef> {
    let t = r.table(v, key)?;
    r.keys(
        &t,
        &["face", "min", "max", "center", "radius", "nearest", "all"],
    )?;
    let given: Vec<&str> = ["face", "min", "center", "nearest", "all"]
        .into_iter()
        .filter(|k| {
            t.get(k).is_some()
                || (*k == "min" && t.get("max").is_some())
                || (*k == "center" && t.get("radius").is_some())
        })
        .collect();
    let expected = "exactly one of face, min + max (a box), center + radius (a disc or sphere), \
                    nearest, all";
    if given.len() != 1 {
        return Err(r.range(
            v,
            key,
            if given.is_empty() {
                "an empty selection".into()
            } else {
                format!("{} together", given.join(" and "))
            },
            expected.into(),
        ));
    }
    Ok(match given[0] {
        "face" => {
            let fv = t
                .get("face")
                .ok_or_else(|| r.missing(&t, "face", expected))?;
            let names: Vec<String> = AXES[..d]
                .iter()
                .flat_map(|a| [format!("{a}_min"), format!("{a}_max")])
                .collect();
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let f = r.choice(fv, &t.key("face"), &refs)?;
            let i = refs.iter().position(|x| *x == f).unwrap_or(0);
            SelectDef::Face {
                axis: i / 2,
                max: i % 2 == 1,
            }
        }
        "min" => {
            let get = |k: &str| {
                t.get(k)
                    .ok_or_else(|| r.missing(&t, k, &format!("{d} numbers [m] (box corner)")))
            };
            let min = r.vec(get("min")?, &t.key("min"), d, "m")?;
            let max = r.vec(get("max")?, &t.key("max"), d, "m")?;
            if let Some(a) = (0..d).find(|&a| min[a] > max[a]) {
                return Err(r.range(
                    get("max")?,
                    &t.key("max"),
                    format!(
                        "max[{a}] = {} m < min[{a}] = {} m",
                        fmt_num(max[a]),
                        fmt_num(min[a])
                    ),
                    "max >= min on every axis".into(),
                ));
            }
            SelectDef::Box { min, max }
        }
        "center" => {
            let get = |k: &str, what: &str| t.get(k).ok_or_else(|| r.missing(&t, k, what));
            let center = r.vec(
                get("center", &format!("{d} numbers [m] (the centre)"))?,
                &t.key("center"),
                d,
                "m",
            )?;
            let radius =
                r.positive(get("radius", "the radius [m], > 0")?, &t.key("radius"), "m")?;
            SelectDef::Ball { center, radius }
        }
        "nearest" => {
            let nv = t
                .get("nearest")
                .ok_or_else(|| r.missing(&t, "nearest", expected))?;
            SelectDef::Nearest(r.vec(nv, &t.key("nearest"), d, "m")?)
        }
        _ => {
            let av = t.get("all").ok_or_else(|| r.missing(&t, "all", expected))?;
            if !r.boolean(av, &t.key("all"))? {
                return Err(r.range(av, &t.key("all"), "false".into(), "true".into()));
            }
            SelectDef::All
        }
    })
}

/// Keys of `[solver]` that only ADR takes.
const ADR_KEYS: [&str; 4] = [
    "max_steps",
    "damping_cap",
    "density_safety",
    "divergence_limit",
];
/// Keys of `[solver]` that only the static solver takes.
const STATIC_KEYS: [&str; 4] = ["krylov", "preconditioner", "form", "max_iterations"];

/// `[solver]`: ADR's parameters, and the static solver's when `method =
/// "static"`. `breaks`: the scene has a failure criterion or a loading
/// schedule, which only ADR follows unless `events`: the schedule is the
/// event scheme's, whose solves are static (the default method then).
fn read_solver(
    r: &mut Reader,
    t: &Tab,
    defaults: AdrParams,
    breaks: bool,
    scheme: Option<Scheme>,
) -> R<(AdrParams, Option<StaticParams>)> {
    r.keys(t, &keys_of("solver"))?;
    let events = scheme == Some(Scheme::Events);
    let method = match t.get("method") {
        Some(v) => r.choice(v, &t.key("method"), &["adr", "static"])?,
        None if events => "static",
        None => "adr",
    };
    if events && method == "adr" {
        let v = t
            .get("method")
            .ok_or_else(|| r.missing(t, "method", "a method"))?;
        return Err(r.range(
            v,
            &t.key("method"),
            "\"adr\"".into(),
            "\"static\" with [loading] scheme = \"event_driven\" (every event is one linear \
             solve of the current bonds; ADR belongs to the relaxation schemes)"
                .into(),
        ));
    }
    // keys of the other method are refused, not ignored
    let (foreign, own): (&[&str], &[&str]) = if method == "static" {
        (&ADR_KEYS, &STATIC_KEYS)
    } else {
        (&STATIC_KEYS, &ADR_KEYS)
    };
    for k in foreign {
        if let Some(v) = t.get(k) {
            return Err(r.range(
                v,
                &t.key(k),
                format!("`{k}` with method = \"{method}\""),
                format!(
                    "with method = \"{method}\" the keys tolerance, {} (`{k}` belongs to method = \"{}\")",
                    own.join(", "),
                    if method == "static" { "adr" } else { "static" }
                ),
            ));
        }
    }
    if method == "static" {
        // the paper's scheme is one ADR step per increment, and a fracture
        // scene without [loading] relaxes and breaks in rounds: both relax
        let relaxes = match scheme {
            Some(s) => s == Scheme::StepPerIncrement,
            None => breaks,
        };
        if relaxes {
            let v = t
                .get("method")
                .ok_or_else(|| r.missing(t, "method", "a method"))?;
            return Err(r.range(
                v,
                &t.key("method"),
                "\"static\"".into(),
                "\"adr\" for [loading] scheme = \"step_per_increment\" (one ADR step per \
                 increment) and for a fracture scene without [loading]; a static solve serves \
                 elastic scenes and the quasi_static and event_driven schemes"
                    .into(),
            ));
        }
        return read_static(r, t, scheme.is_some()).map(|p| (defaults, Some(p)));
    }
    let mut p = defaults;
    if let Some(v) = t.get("tolerance") {
        p.tolerance = r.num(v, &t.key("tolerance"), t.unit("tolerance"))?;
    }
    if let Some(v) = t.get("max_steps") {
        p.max_steps = r.count(v, &t.key("max_steps"), 1)?;
    }
    if let Some(v) = t.get("damping_cap") {
        p.damping_cap = r.num(v, &t.key("damping_cap"), t.unit("damping_cap"))?;
    }
    if let Some(v) = t.get("density_safety") {
        p.density_safety = r.num(v, &t.key("density_safety"), t.unit("density_safety"))?;
    }
    if let Some(v) = t.get("divergence_limit") {
        p.divergence_limit = r.num(v, &t.key("divergence_limit"), t.unit("divergence_limit"))?;
    }
    // the solver's own validation, reported on the key it names
    if let Err(e) = p.validate() {
        let (line, key) = located(r, t, e.parameter);
        return Err(r.err(
            line,
            &key,
            Problem::OutOfRange {
                value: fmt_num(e.value),
                allowed: e.allowed,
            },
        ));
    }
    Ok((p, None))
}

/// The static solver's keys of `[solver]` (defaults: BiCGSTAB + multigrid
/// on the paper's form, the form ADR relaxes, tolerance 1e-8; for the
/// solves of a loading run (`loading`: the event or the quasi-static
/// scheme), the event solver's defaults, tuned for many warm-started
/// solves on a cracking lattice).
fn read_static(r: &mut Reader, t: &Tab, loading: bool) -> R<StaticParams> {
    let mut p = if loading {
        EventParams::default().solver
    } else {
        StaticParams {
            form: Form::Paper,
            method: Method::BiCgStab,
            preconditioner: Preconditioner::Multigrid,
            ..StaticParams::default()
        }
    };
    if let Some(v) = t.get("krylov") {
        p.method = r.named(v, &t.key("krylov"), &KRYLOV)?;
    }
    if let Some(v) = t.get("preconditioner") {
        p.preconditioner = r.named(v, &t.key("preconditioner"), &PRECONDITIONERS)?;
    }
    if let Some(v) = t.get("form") {
        p.form = r.named(v, &t.key("form"), &FORMS)?;
    }
    if let Some(v) = t.get("tolerance") {
        p.tolerance = r.num(v, &t.key("tolerance"), t.unit("tolerance"))?;
    }
    if let Some(v) = t.get("max_iterations") {
        p.max_iterations = r.count(v, &t.key("max_iterations"), 1)?;
    }
    // the solver's own validation, reported on the key of the scene file
    if let Err(e) = p.validate() {
        let value = match e.parameter {
            // the method is refused with the form, not for a number
            Parameter::StaticMethod => "\"cg\" with form = \"paper\"".to_string(),
            _ => fmt_num(e.value),
        };
        let (line, key) = located(r, t, e.parameter);
        return Err(r.err(
            line,
            &key,
            Problem::OutOfRange {
                value,
                allowed: e.allowed,
            },
        ));
    }
    Ok(p)
}

/// The line and key path in `t` of the key that sets core parameter `p`
/// ([`scene_key`]): the key's own line when the file has it, else the
/// table's (a default out of range, or a parameter no key sets).
fn located(r: &Reader, t: &Tab, p: Parameter) -> (usize, String) {
    match scene_key(p).key {
        Some(k) => (
            t.get(k).map(|v| r.line(v.span())).unwrap_or(t.line),
            t.key(k),
        ),
        None => (t.line, t.path.clone()),
    }
}

fn read_loading(r: &mut Reader, t: &Tab, fractures: bool) -> R<LoadingDef> {
    r.keys(t, &keys_of("loading"))?;
    let names: Vec<&str> = SCHEMES.iter().map(|(n, _)| *n).collect();
    let sv = t
        .get("scheme")
        .ok_or_else(|| r.missing(t, "scheme", &quoted_or(&names)))?;
    let scheme = r.named(sv, &t.key("scheme"), &SCHEMES)?;
    let iv = t
        .get("increments")
        .ok_or_else(|| r.missing(t, "increments", "the number of load increments (>= 1)"))?;
    let increments = r.count(iv, &t.key("increments"), 1)?;
    let drop_fraction = match t.get("drop_fraction") {
        Some(v) => {
            let x = r.num(v, &t.key("drop_fraction"), t.unit("drop_fraction"))?;
            if !(0.0..1.0).contains(&x) {
                return Err(r.range(
                    v,
                    &t.key("drop_fraction"),
                    fmt_num(x),
                    t.range("drop_fraction"),
                ));
            }
            x
        }
        None => LoadingParams::default().drop_fraction,
    };
    let record_every = match t.get("record_every") {
        Some(v) => r.count(v, &t.key("record_every"), 1)?,
        None => 1,
    };
    let preload_fraction = match t.get("preload_fraction") {
        Some(v) => {
            let key = t.key("preload_fraction");
            let x = r.num(v, &key, t.unit("preload_fraction"))?;
            if !fractures {
                return Err(r.range(
                    v,
                    &key,
                    fmt_num(x),
                    "only with fracture_energy or critical_energy in [material] (the start is a \
                     fraction of the load at which the first bond breaks)"
                        .into(),
                ));
            }
            if !(x > 0.0 && x < 1.0) {
                return Err(r.range(v, &key, fmt_num(x), t.range("preload_fraction")));
            }
            Some(x)
        }
        None => None,
    };
    let mut def = LoadingDef {
        preload_fraction,
        drop_fraction,
        record_every,
        ..LoadingDef::new(scheme, increments)
    };
    read_event_keys(r, t, &mut def)?;
    Ok(def)
}

/// The keys of `[loading]` that only `scheme = "event_driven"` takes, and
/// the one it refuses (`preload_fraction`: its first event is exact, there
/// is no elastic approach to shorten).
fn read_event_keys(r: &mut Reader, t: &Tab, def: &mut LoadingDef) -> R<()> {
    let events = def.scheme == Scheme::Events;
    let scheme = name_of(&SCHEMES, &def.scheme);
    if !events {
        for k in ["group_tolerance", "avalanche"] {
            if let Some(v) = t.get(k) {
                return Err(r.range(
                    v,
                    &t.key(k),
                    format!("`{k}` with scheme = \"{scheme}\""),
                    format!("scheme = \"event_driven\" (`{k}` sets how its events break bonds)"),
                ));
            }
        }
        return Ok(());
    }
    if let Some(v) = t.get("preload_fraction") {
        let x = r.num(v, &t.key("preload_fraction"), t.unit("preload_fraction"))?;
        return Err(r.range(
            v,
            &t.key("preload_fraction"),
            fmt_num(x),
            "no preload_fraction with scheme = \"event_driven\" (its first event is the exact \
             first break, with nothing to relax before it): remove the key"
                .into(),
        ));
    }
    if let Some(v) = t.get("group_tolerance") {
        let key = t.key("group_tolerance");
        let x = r.num(v, &key, t.unit("group_tolerance"))?;
        if !(x.is_finite() && (0.0..=0.1).contains(&x)) {
            return Err(r.range(v, &key, fmt_num(x), t.range("group_tolerance")));
        }
        def.group_tolerance = x;
    }
    if let Some(v) = t.get("avalanche") {
        def.avalanche = r.named(v, &t.key("avalanche"), &AVALANCHES)?;
    }
    Ok(())
}

fn read_output(r: &mut Reader, t: &Tab, loaded: bool) -> R<OutputDef> {
    r.keys(t, &keys_of("output"))?;
    let names = ["displacement", "damage", "strain", "stress"];
    let mut fields = Vec::new();
    match t.get("fields") {
        Some(v) => {
            let DeValue::Array(a) = v.get_ref() else {
                return Err(r.wrong(
                    v,
                    &t.key("fields"),
                    &format!("an array from {}", quoted(&names)),
                ));
            };
            for (i, x) in a.iter().enumerate() {
                let f = match r.choice(x, &format!("{}[{i}]", t.key("fields")), &names)? {
                    "displacement" => Field::Displacement,
                    "damage" => Field::Damage,
                    "strain" => Field::Strain,
                    _ => Field::Stress,
                };
                if !fields.contains(&f) {
                    fields.push(f);
                }
            }
        }
        None => {
            fields = vec![
                Field::Displacement,
                Field::Damage,
                Field::Strain,
                Field::Stress,
            ]
        }
    }
    let vtk = match t.get("vtk") {
        Some(v) => r.boolean(v, &t.key("vtk"))?,
        None => true,
    };
    let checkpoint_every = match t.get("checkpoint_every") {
        Some(v) => r.count(v, &t.key("checkpoint_every"), 0)?,
        None => 0,
    };
    let checkpoint_minutes = match t.get("checkpoint_minutes") {
        Some(v) => Some(r.positive(
            v,
            &t.key("checkpoint_minutes"),
            t.unit("checkpoint_minutes"),
        )?),
        None => None,
    };
    let series_every = match t.get("series_every") {
        Some(v) => {
            let n = r.count(v, &t.key("series_every"), 0)?;
            if n > 0 && !loaded {
                return Err(r.range(
                    v,
                    &t.key("series_every"),
                    n.to_string(),
                    "0: a series needs a loading run (a [loading] table and a `rate`)".into(),
                ));
            }
            n
        }
        None => 0,
    };
    Ok(OutputDef {
        fields,
        vtk,
        checkpoint_every,
        checkpoint_minutes,
        series_every,
    })
}

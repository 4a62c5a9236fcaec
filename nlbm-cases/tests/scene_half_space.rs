//! The half-space of `[[remove]]` (`shape = "half_space"`): which
//! particles it removes (those strictly beyond the plane; those on it
//! stay), in 2D and 3D, whatever the normal's length; the file text it is
//! written as and read back from; and the reader's and builder's messages
//! for a bad one.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::scene::{BuiltScene, Scene, ShapeDef};

/// A 2D plate of `nx x ny` cells of 1 m (round numbers: every centre and
/// every dot product below is exact in binary), one `[[remove]]` table.
fn plate(nx: usize, ny: usize, remove: &str) -> String {
    format!(
        "[lattice]\ndim = 2\nspacing = 1.0\nextent = [{nx}.0, {ny}.0]\nplane = \"stress\"\n\
         thickness = 1.0\n\n[material]\nyoungs_modulus = 1e9\npoisson_ratio = 0.25\n\
         density = 1000\n\n[[remove]]\n{remove}"
    )
}

/// A 3D block of `n` cells of 1 m, one `[[remove]]` table.
fn block(n: [usize; 3], remove: &str) -> String {
    format!(
        "[lattice]\ndim = 3\nspacing = 1.0\nextent = [{}.0, {}.0, {}.0]\n\n[material]\n\
         youngs_modulus = 1e9\npoisson_ratio = 0.25\ndensity = 1000\n\n[[remove]]\n{remove}",
        n[0], n[1], n[2]
    )
}

/// The particle positions of a scene text, sorted [m].
fn positions(text: &str) -> Vec<Vec<f64>> {
    let s = Scene::parse("t.toml", text).unwrap();
    let mut p: Vec<Vec<f64>> = match s.build(u128::MAX).unwrap() {
        BuiltScene::Two(b) => {
            let l = &b.model.lattice;
            (0..l.len()).map(|i| l.position(i).to_vec()).collect()
        }
        BuiltScene::Three(b) => {
            let l = &b.model.lattice;
            (0..l.len()).map(|i| l.position(i).to_vec()).collect()
        }
    };
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    p
}

/// The cell centres of an `n` box of 1 m cells that the test keeps,
/// sorted [m]: counted here from the grid, not by the builder.
fn centres<const D: usize>(n: [usize; D], keep: impl Fn(&[f64]) -> bool) -> Vec<Vec<f64>> {
    let total: usize = n.iter().product();
    let mut out: Vec<Vec<f64>> = (0..total)
        .map(|c| {
            let mut rest = c;
            (0..D)
                .map(|d| {
                    let g = rest % n[d];
                    rest /= n[d];
                    g as f64 + 0.5
                })
                .collect::<Vec<f64>>()
        })
        .filter(|x| keep(x))
        .collect();
    out.sort_by(|a, b| a.partial_cmp(b).unwrap());
    out
}

#[test]
fn a_half_plane_removes_the_centres_beyond_it_and_keeps_those_on_it() {
    // the plane x + y = 3 through the centres (0.5, 2.5), (1.5, 1.5),
    // (2.5, 0.5): they stay, every centre with x + y > 3 goes
    let text = plate(
        4,
        4,
        "shape = \"half_space\"\npoint = [2.5, 0.5]\nnormal = [1, 1]\n",
    );
    let kept = positions(&text);
    assert_eq!(kept, centres([4, 4], |x| x[0] + x[1] <= 3.0));
    // 1 + 2 + 3 centres on and below the diagonal
    assert_eq!(kept.len(), 6);
    for on in [[0.5, 2.5], [1.5, 1.5], [2.5, 0.5]] {
        assert!(kept.contains(&on.to_vec()), "{on:?} on the plane is kept");
    }
    // a plane through a column of centres keeps the column
    let column = plate(
        5,
        2,
        "shape = \"half_space\"\npoint = [2.5, 7.0]\nnormal = [1.0, 0.0]\n",
    );
    assert_eq!(positions(&column), centres([5, 2], |x| x[0] <= 2.5));
}

#[test]
fn the_normal_gives_a_direction_only() {
    // the same half-plane with the normal at lengths 1e-300, 1 and 1e300:
    // the same particles (the builder scales it by a power of two)
    let with = |n: &str| {
        positions(&plate(
            7,
            5,
            &format!("shape = \"half_space\"\npoint = [3.2, 2.1]\nnormal = {n}\n"),
        ))
    };
    let unit = with("[1.0, -2.0]");
    assert_eq!(
        unit,
        centres([7, 5], |x| (x[0] - 3.2) - 2.0 * (x[1] - 2.1) <= 0.0)
    );
    assert!(unit.len() > 5 && unit.len() < 30, "{} kept", unit.len());
    assert_eq!(with("[1e-300, -2e-300]"), unit);
    assert_eq!(with("[1e300, -2e300]"), unit);
}

#[test]
fn a_half_space_cuts_a_3d_block() {
    // a face of the block (axis-aligned) and a plane at an angle to every
    // axis, each against the centres counted here
    let face = block(
        [4, 3, 3],
        "shape = \"half_space\"\npoint = [0.0, 0.0, 1.0]\nnormal = [0.0, 0.0, -1.0]\n",
    );
    assert_eq!(positions(&face), centres([4, 3, 3], |x| x[2] >= 1.0));
    let slant = block(
        [6, 5, 4],
        "shape = \"half_space\"\npoint = [3.0, 2.0, 2.0]\nnormal = [1.0, 2.0, -1.0]\n",
    );
    let kept = positions(&slant);
    assert_eq!(
        kept,
        centres([6, 5, 4], |x| (x[0] - 3.0) + 2.0 * (x[1] - 2.0)
            - (x[2] - 2.0)
            <= 0.0)
    );
    assert!(kept.len() > 20 && kept.len() < 100, "{} kept", kept.len());
}

#[test]
fn four_half_planes_cut_a_diamond() {
    // the diamond |x - 4| + |y - 4| <= 3 from an 8 x 8 box: centres on the
    // edges (|x - 4| + |y - 4| = 3) stay
    let mut t = plate(
        8,
        8,
        "shape = \"half_space\"\npoint = [4.0, 1.0]\nnormal = [1.0, -1.0]\n",
    );
    for (p, n) in [
        ("[7.0, 4.0]", "[1.0, 1.0]"),
        ("[4.0, 7.0]", "[-1.0, 1.0]"),
        ("[1.0, 4.0]", "[-1.0, -1.0]"),
    ] {
        t += &format!("\n[[remove]]\nshape = \"half_space\"\npoint = {p}\nnormal = {n}\n");
    }
    assert_eq!(
        positions(&t),
        centres([8, 8], |x| (x[0] - 4.0).abs() + (x[1] - 4.0).abs() <= 3.0)
    );
}

#[test]
fn a_half_space_is_written_and_read_back() {
    for text in [
        plate(
            6,
            4,
            "shape = \"half_space\"\npoint = [0.1, 0.3]\nnormal = [1, -1]\n",
        ),
        block(
            [3, 3, 3],
            "shape = \"half_space\"\npoint = [1.5, 1.5, 2.0]\nnormal = [0.0, 0.5, 1.0]\n",
        ),
    ] {
        let s = Scene::parse("t.toml", &text).unwrap();
        let written = s.to_toml();
        assert!(written.contains("shape = \"half_space\""), "{written}");
        let back = Scene::parse("w.toml", &written).unwrap();
        assert_eq!(back.description(), s.description(), "{written}");
        assert_eq!(back.to_toml(), written);
        let ShapeDef::HalfSpace { point, normal } = &back.remove[0] else {
            panic!("{:?}", back.remove);
        };
        assert_eq!(point.len(), normal.len());
    }
    // the writer's numbers as a person types them: the noise of
    // arithmetic dropped (the writer's `typed`)
    let s = Scene::parse(
        "t.toml",
        &plate(
            6,
            4,
            "shape = \"half_space\"\npoint = [3.0, 0.30000000000000004]\nnormal = [1, -1]\n",
        ),
    )
    .unwrap();
    let written = s.to_toml();
    assert!(written.contains("point = [3.0, 0.3]"), "{written}");
    assert!(written.contains("normal = [1.0, -1.0]"), "{written}");
}

/// The message of a rejected scene text (read or build).
fn rejected(text: &str) -> String {
    match Scene::parse("bad.toml", text) {
        Err(e) => e.to_string(),
        Ok(s) => match s.build(u128::MAX) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted:\n{text}"),
        },
    }
}

#[test]
fn bad_half_spaces_are_refused_with_file_line_key_and_range() {
    let hs = |keys: &str| plate(4, 4, &format!("shape = \"half_space\"\n{keys}"));
    // the [[remove]] table starts on line 13, `shape` on 14, the keys follow
    for (keys, want) in [
        (
            "point = [1.0, 1.0]\nnormal = [0, 0.0]\n",
            "bad.toml:16: key `remove[0].normal`: value [0.0, 0.0] (length 0), allowed: 2 finite \
             numbers, not all 0 (the direction out of the kept material; any length)",
        ),
        (
            "point = [1.0, 1.0]\nnormal = [1.0, 0.0, 0.0]\n",
            "bad.toml:16: key `remove[0].normal`: value of 3 entries, allowed: an array of 2 \
             numbers [-]",
        ),
        (
            "point = [1.0, 1.0, 1.0]\nnormal = [1.0, 0.0]\n",
            "bad.toml:15: key `remove[0].point`: value of 3 entries, allowed: an array of 2 \
             numbers [m]",
        ),
        (
            "point = [1.0, 1.0]\nnormal = [nan, 1.0]\n",
            "bad.toml:16: key `remove[0].normal[0]`: value nan is not a finite number",
        ),
        (
            "point = [1.0, inf]\nnormal = [1.0, 1.0]\n",
            "bad.toml:15: key `remove[0].point[1]`: value inf is not a finite number",
        ),
        (
            "point = [1.0, 1.0]\n",
            "bad.toml:13: key `remove[0].normal`: missing value, required: 2 numbers [-] (the \
             direction out of the kept material)",
        ),
        (
            "normal = [1.0, 1.0]\n",
            "bad.toml:13: key `remove[0].point`: missing value, required: 2 numbers [m]",
        ),
        (
            "point = [1.0, 1.0]\nnormal = [1.0, 1.0]\nradius = 1.0\n",
            "bad.toml:17: key `remove[0].radius`: unknown key, allowed: shape, point, normal",
        ),
        (
            "point = [1.0, 1.0]\nnormals = [1.0, 1.0]\n",
            "bad.toml:16: key `remove[0].normals`: unknown key (did you mean `normal`?)",
        ),
        // beyond the body: removes nothing
        (
            "point = [9.0, 0.0]\nnormal = [1.0, 0.0]\n",
            "bad.toml:13: key `remove[0]`: the removed half-plane holds no particle centre, \
             allowed: a shape that overlaps the body [0e0..4e0 x 0e0..4e0] m",
        ),
        // before the body: removes everything
        (
            "point = [-1.0, 0.0]\nnormal = [1.0, 0.0]\n",
            "key `remove`: the removed shapes leave no particle",
        ),
    ] {
        let e = rejected(&hs(keys));
        assert!(e.contains(want), "expected `{want}` in: {e}");
    }
    // a misspelt shape suggests the name; a missing one lists the shapes
    // of the dimension
    let e = rejected(&plate(4, 4, "shape = \"half-space\"\n"));
    assert!(
        e.contains("bad.toml:14: key `remove[0].shape`: value \"half-space\" (did you mean \"half_space\"?), allowed: one of \"circle\", \"box\", \"half_space\""),
        "{e}"
    );
    let e = rejected(&block([3, 3, 3], "point = [1.0, 1.0, 1.0]\n"));
    assert!(
        e.contains("key `remove[0].shape`: missing value, required: \"sphere\", \"box\", \"cylinder\" or \"half_space\""),
        "{e}"
    );
}

#[test]
fn a_half_space_described_in_code_is_checked_when_built() {
    // a case builder's scene does not pass the reader: the builder checks
    let text = plate(
        4,
        4,
        "shape = \"half_space\"\npoint = [1.0, 1.0]\nnormal = [1.0, 0.0]\n",
    );
    let good = Scene::parse("code", &text).unwrap();
    for (shape, want) in [
        (
            ShapeDef::HalfSpace {
                point: vec![1.0, 1.0],
                normal: vec![0.0, -0.0],
            },
            "key `remove[0].normal`: value [0.0, -0.0] (length 0)",
        ),
        (
            ShapeDef::HalfSpace {
                point: vec![1.0, 1.0],
                normal: vec![1.0, f64::NAN],
            },
            "key `remove[0].normal`: value [1.0, NaN], allowed: 2 finite numbers",
        ),
        (
            ShapeDef::HalfSpace {
                point: vec![1.0],
                normal: vec![1.0, 0.0],
            },
            "key `remove[0].point`: value [1.0], allowed: 2 finite numbers [m]",
        ),
    ] {
        let mut s = good.clone();
        s.remove = vec![shape];
        let e = s.build(u128::MAX).err().unwrap().to_string();
        assert!(e.contains(want), "expected `{want}` in: {e}");
    }
}

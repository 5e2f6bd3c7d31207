//! ASCII STL parser (`solid` / `facet normal` / `outer loop` / `vertex` / `endloop` /
//! `endfacet` / `endsolid`), line-based, keywords case-insensitive, several solids allowed.

use glam::DVec3;

use super::mesh_io::{finish, LoadedMesh, MeshError, Welder};

const FIX: &str = "the file is not valid ASCII STL: re-export it (binary STL is fine too)";

/// Iterates `(1-based line number, trimmed text)` over the lines of `bytes`.
pub(crate) fn lines<'a>(
    bytes: &'a [u8],
    source: &'a str,
    fix: &'static str,
) -> impl Iterator<Item = Result<(usize, &'a str), MeshError>> + 'a {
    bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .map(move |(i, raw)| {
            std::str::from_utf8(raw)
                .map(|s| (i + 1, s.trim()))
                .map_err(|_| MeshError::Syntax {
                    path: source.to_string(),
                    line: i + 1,
                    message: "not text (invalid UTF-8)".into(),
                    fix,
                })
        })
}

/// Parses three finite numbers from `tokens` (after scaling by `scale`).
pub(crate) fn parse_xyz<'a>(
    tokens: &mut impl Iterator<Item = &'a str>,
    scale: f64,
    source: &str,
    line: usize,
    fix: &'static str,
) -> Result<DVec3, MeshError> {
    let mut xyz = [0.0; 3];
    for x in &mut xyz {
        let token = tokens.next().ok_or_else(|| MeshError::Syntax {
            path: source.to_string(),
            line,
            message: "expected three coordinates".into(),
            fix,
        })?;
        *x = token.parse::<f64>().map_err(|_| MeshError::Syntax {
            path: source.to_string(),
            line,
            message: format!("{:?} is not a number", truncate(token)),
            fix,
        })?;
    }
    let v = DVec3::from_array(xyz) * scale;
    if !v.is_finite() {
        return Err(MeshError::NonFinite {
            path: source.to_string(),
            location: format!("line {line}"),
        });
    }
    Ok(v)
}

/// At most 40 characters of `s`, for messages.
pub(crate) fn truncate(s: &str) -> String {
    s.chars().take(40).collect()
}

#[derive(PartialEq)]
enum State {
    Outside,
    Solid,
    Facet,
    Loop,
    LoopDone,
}

/// Parses ASCII STL bytes into a welded mesh scaled by `scale`.
pub(crate) fn parse(bytes: &[u8], source: &str, scale: f64) -> Result<LoadedMesh, MeshError> {
    let mut state = State::Outside;
    let mut welder = Welder::default();
    let mut corners: Vec<DVec3> = Vec::new();
    let mut last_line = 0;
    let syntax = |line: usize, message: String| MeshError::Syntax {
        path: source.to_string(),
        line,
        message,
        fix: FIX,
    };
    for item in lines(bytes, source, FIX) {
        let (line, text) = item?;
        last_line = line;
        let mut tokens = text.split_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let is = |k: &str| keyword.eq_ignore_ascii_case(k);
        state = match state {
            State::Outside if is("solid") => State::Solid,
            State::Solid if is("facet") => State::Facet,
            State::Solid if is("endsolid") => State::Outside,
            State::Facet if is("outer") => State::Loop,
            State::Loop if is("vertex") => {
                corners.push(parse_xyz(&mut tokens, scale, source, line, FIX)?);
                State::Loop
            }
            State::Loop if is("endloop") => {
                if corners.len() < 3 {
                    return Err(syntax(
                        line,
                        format!("a facet loop has {} vertices, 3 needed", corners.len()),
                    ));
                }
                let ids: Vec<u32> = corners.iter().map(|&v| welder.vertex(v)).collect();
                for k in 1..ids.len() - 1 {
                    welder.mesh.triangles.push([ids[0], ids[k], ids[k + 1]]);
                }
                corners.clear();
                State::LoopDone
            }
            State::LoopDone if is("endfacet") => State::Solid,
            _ => {
                let expected = match state {
                    State::Outside => "\"solid\"",
                    State::Solid => "\"facet\" or \"endsolid\"",
                    State::Facet => "\"outer loop\"",
                    State::Loop => "\"vertex\" or \"endloop\"",
                    State::LoopDone => "\"endfacet\"",
                };
                return Err(syntax(
                    line,
                    format!("expected {expected}, found {:?}", truncate(keyword)),
                ));
            }
        };
    }
    let mut warnings = Vec::new();
    match state {
        State::Outside => {}
        State::Solid => warnings.push(format!("{source}: missing final \"endsolid\"")),
        _ => {
            return Err(syntax(
                last_line,
                "the file ends inside a facet (truncated?)".into(),
            ))
        }
    }
    finish(welder.mesh, source, warnings)
}

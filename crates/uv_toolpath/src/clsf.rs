//! NX CLSF / APT cutter-location files, read into tool tips and tool axes.
//!
//! Motion records:
//! * `GOTO/x,y,z[,i,j,k]` — the tool axis `i,j,k` is modal: a GOTO with only `x,y,z` keeps
//!   the last axis (initially `0,0,1`). The axis points from the tip towards the spindle.
//! * `GODLTA/dx,dy,dz[,i,j,k]` — the same, relative to the last position.
//! * `FROM/x,y,z[,i,j,k]` — the start position, imported as a link (non-print) point.
//! * `RAPID` — the next motion record is a link move (ISO 4343: one-shot). A `FEDRAT/`
//!   between `RAPID` and the motion cancels it.
//!
//! Honoured: `MSYS/x0,y0,z0,xi,xj,xk,yi,yj,yk` — the following coordinates are in that
//! system; they are mapped into the workpiece frame (the frame MSYS is written in) by
//! `workpiece_from_msys` (origin, X axis, Y axis, Z = X × Y, re-orthonormalised).
//! `UNITS/MM|INCHES` (NX) and `UNIT/MM|INCH` (APT); without them the unit word of the
//! first `FEDRAT/` (`MMPM`, `MMPR`, `IPM`, `IPR`) decides, and without either millimetres
//! are assumed with a warning. The units are settled before the first value that needs
//! them, so an `MSYS/` origin given before `UNITS/INCHES` is in inches too.
//! `TOOL PATH/` … `END-OF-PATH` brackets an operation: text after `END-OF-PATH` that does
//! not start another `TOOL PATH/` (an NX listing footer) is ignored with a warning, and a
//! `TOOL PATH/` without its `END-OF-PATH` (a file cut at a record boundary) is a warning
//! naming the last record's line.
//! `$$` comments (whole line or trailing), `$` line continuation.
//!
//! Accepted and ignored: `TOOL PATH/`, `TLDATA/`, `PAINT/`, `LOAD/`, `SELECT/`, `SPINDL/`,
//! `COOLNT/`, `CUTTER/`, `MULTAX`, `PPRINT/`, `INSERT/`, `PARTNO`, `MACHIN/`, `OPSKIP`,
//! `OPSTOP`, `STOP`, `END`, `FINI`, `DELAY/`, `AUXFUN/`, `SEQNO/`, `CLRSRF/`, `CUTCOM/OFF`,
//! `CYCLE/OFF`, `END-OF-PATH`.
//!
//! Rejected: `CIRCLE/`, `MOVARC/`, `GOHOME`, `CYCLE/` (other than OFF), `CUTCOM/` (other
//! than OFF), `ROTABL/`, `ROTATE/`, `ROTHED/`, `TRANS/`, `COPY/`, `INDEX/`, `TRACUT/`,
//! `REFSYS/`, `MODE/`. Any other record is ignored with a warning naming its line.

use nalgebra::{Matrix3, Vector3};

use crate::error::{snippet, Result, ToolpathError, Warning};
use crate::lex::parse_number;
use crate::ToolPose;

const MM_PER_INCH: f64 = 25.4;
const MAX_WARNINGS: usize = 200;
/// Tool vectors shorter than this are rejected; others are normalised.
const MIN_AXIS_NORM: f64 = 1e-9;

/// A parsed CLSF file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClsfPath {
    /// Tool poses in the workpiece frame, mm.
    pub poses: Vec<ToolPose>,
    /// Things accepted but worth telling.
    pub warnings: Vec<Warning>,
    /// Lines read.
    pub lines: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Units {
    Mm,
    Inch,
}

struct State<'a> {
    file: &'a str,
    bytes: &'a [u8],
    line: u32,
    line_start: usize,
    /// Line and line start where the current record began (differs after `$` continuations).
    rec_line: u32,
    rec_line_start: usize,
    units: Option<Units>,
    rapid_next: bool,
    last_tip_msys_mm: Option<Vector3<f64>>,
    axis_msys: Vector3<f64>,
    workpiece_from_msys: (Matrix3<f64>, Vector3<f64>),
    warnings: Vec<Warning>,
    suppressed: usize,
    poses: Vec<ToolPose>,
    /// Line of a `TOOL PATH/` not yet closed by `END-OF-PATH`.
    open_path: Option<u32>,
    /// `END-OF-PATH` seen and no `TOOL PATH/` since.
    ended: bool,
    /// Line of the last record read.
    last_record_line: u32,
}

/// Record arguments: up to 12 numbers plus the first keyword, without allocating.
#[derive(Debug, Default)]
struct Args {
    numbers: [f64; 12],
    count: usize,
    first_keyword: Option<(usize, usize)>,
    too_many: bool,
}

impl State<'_> {
    /// Line and 1-based column of byte `at` (in the current line or the record's first).
    fn loc(&self, at: usize) -> (u32, u32) {
        let (line, start) = if at >= self.line_start {
            (self.line, self.line_start)
        } else {
            (self.rec_line, self.rec_line_start)
        };
        (
            line,
            u32::try_from(at.saturating_sub(start) + 1).unwrap_or(u32::MAX),
        )
    }
    fn err_syntax(&self, at: usize, expected: &'static str) -> ToolpathError {
        ToolpathError::Syntax {
            file: self.file.to_owned(),
            line: self.loc(at).0,
            col: self.loc(at).1,
            text: snippet(&self.bytes[at..]),
            expected,
        }
    }
    fn err_unsupported(&self, at: usize, why: &'static str) -> ToolpathError {
        ToolpathError::Unsupported {
            file: self.file.to_owned(),
            line: self.loc(at).0,
            col: self.loc(at).1,
            text: snippet(&self.bytes[at..]),
            why,
        }
    }
    fn err_invalid(&self, at: usize, why: String) -> ToolpathError {
        ToolpathError::InvalidValue {
            file: self.file.to_owned(),
            line: self.loc(at).0,
            col: self.loc(at).1,
            text: snippet(&self.bytes[at..]),
            why,
        }
    }
    fn warn(&mut self, at: usize, message: String) {
        if self.warnings.len() >= MAX_WARNINGS {
            self.suppressed += 1;
            return;
        }
        self.warnings.push(Warning {
            file: self.file.to_owned(),
            line: self.loc(at).0,
            col: self.loc(at).1,
            text: snippet(&self.bytes[at..]),
            message,
        });
    }
    fn scale(&self) -> f64 {
        if self.units == Some(Units::Inch) {
            MM_PER_INCH
        } else {
            1.0
        }
    }
}

/// Parses a CLSF/APT file.
pub fn parse_clsf(file: &str, bytes: &[u8]) -> Result<ClsfPath> {
    let mut st = State {
        file,
        bytes,
        line: 1,
        line_start: 0,
        rec_line: 1,
        rec_line_start: 0,
        units: None,
        rapid_next: false,
        last_tip_msys_mm: None,
        axis_msys: Vector3::z(),
        workpiece_from_msys: (Matrix3::identity(), Vector3::zeros()),
        warnings: Vec::new(),
        suppressed: 0,
        poses: Vec::with_capacity(bytes.len() / 48 + 1),
        open_path: None,
        ended: false,
        last_record_line: 0,
    };
    let n = bytes.len();
    let mut i = 0usize;
    loop {
        st.line_start = i;
        i = record(&mut st, i)?;
        if i >= n {
            break;
        }
        i += 1;
        st.line = st.line.saturating_add(1);
    }
    if let Some(opened) = st.open_path {
        let last = st.last_record_line;
        st.warnings.push(Warning {
            file: file.to_owned(),
            line: last,
            col: 1,
            text: String::new(),
            message: format!(
                "no END-OF-PATH for the TOOL PATH/ of line {opened}: the file may be cut short; its last record is on line {last}"
            ),
        });
    }
    if st.suppressed > 0 {
        let count = st.suppressed;
        st.warnings.push(Warning {
            file: file.to_owned(),
            line: st.line,
            col: 1,
            text: String::new(),
            message: format!("{count} further warnings not shown"),
        });
    }
    Ok(ClsfPath {
        poses: st.poses,
        warnings: st.warnings,
        lines: st.line,
    })
}

fn is_blank(b: u8) -> bool {
    b == b' ' || b == b'\t' || b == b'\r'
}

/// Reads one record starting at `i`; returns the index of the `\n` that ends it.
fn record(st: &mut State<'_>, mut i: usize) -> Result<usize> {
    let bytes = st.bytes;
    st.rec_line = st.line;
    st.rec_line_start = st.line_start;
    while bytes.get(i).copied().is_some_and(is_blank) {
        i += 1;
    }
    let start = i;
    match bytes.get(i) {
        None | Some(b'\n') => return Ok(i),
        Some(b'$') if bytes.get(i + 1) == Some(&b'$') => return Ok(skip_to_eol(bytes, i)),
        _ => {}
    }
    if st.ended {
        let rest = &bytes[i..];
        let next_path = rest.len() >= 9 && rest[..9].eq_ignore_ascii_case(b"TOOL PATH");
        if !next_path {
            st.warn(
                i,
                "text after END-OF-PATH ignored from here to the end of the file (a listing footer?)"
                    .into(),
            );
            return Ok(bytes.len());
        }
    }
    st.last_record_line = st.line;
    let (name, args_start) = record_name(st, start)?;
    if let Some(end) = motion_record(st, name, start, args_start)? {
        return Ok(end);
    }
    other_record(st, name, start, args_start)
}

/// The name of the record starting at `start` (up to `/`, `$$` or the end of the line,
/// trailing blanks dropped; it may contain spaces, as in `TOOL PATH`) and where its
/// arguments start (past the `/`).
fn record_name<'a>(st: &State<'a>, start: usize) -> Result<(&'a [u8], usize)> {
    let bytes = st.bytes;
    let mut j = start;
    while let Some(&b) = bytes.get(j) {
        if b == b'/' || b == b'\n' || (b == b'$' && bytes.get(j + 1) == Some(&b'$')) {
            break;
        }
        j += 1;
    }
    let mut name_end = j;
    while name_end > start && is_blank(bytes[name_end - 1]) {
        name_end -= 1;
    }
    let name = &bytes[start..name_end];
    let has_slash = bytes.get(j) == Some(&b'/');
    if name.is_empty() {
        return Err(st.err_syntax(start, "a record name such as GOTO/ before `/`"));
    }
    if !name
        .iter()
        .all(|&b| b.is_ascii_alphanumeric() || b == b' ' || b == b'-' || b == b'_')
    {
        return Err(st.err_syntax(start, "a record name made of letters, digits, `-` and `_`"));
    }
    Ok((name, if has_slash { j + 1 } else { j }))
}

/// `GOTO/`, `GODLTA/` and `FROM/`, whose arguments are all numbers: the move is read and
/// the end of the record returned. `None` for any other record.
fn motion_record(
    st: &mut State<'_>,
    name: &[u8],
    start: usize,
    args_start: usize,
) -> Result<Option<usize>> {
    let upper = |s: &[u8], want: &[u8]| s.eq_ignore_ascii_case(want);
    let (relative, from) = match name.len() {
        4 if upper(name, b"GOTO") => (false, false),
        6 if upper(name, b"GODLTA") => (true, false),
        4 if upper(name, b"FROM") => (false, true),
        _ => return Ok(None),
    };
    let (args, end) = numbers(st, args_start, start)?;
    if from {
        st.rapid_next = true;
    }
    motion(st, start, &args, relative)?;
    Ok(Some(end))
}

/// Every record other than a motion: modal settings (`RAPID`, `FEDRAT/`, `UNITS/`,
/// `MSYS/`), the operation brackets, the records accepted and ignored, and those refused;
/// returns the end of the record.
fn other_record(st: &mut State<'_>, name: &[u8], start: usize, args_start: usize) -> Result<usize> {
    let bytes = st.bytes;
    let (args, end) = mixed_args(st, args_start)?;
    let keyword = args.first_keyword.map(|(a, b)| &bytes[a..b]);
    let keyword_is = |want: &[u8]| keyword.is_some_and(|k| k.eq_ignore_ascii_case(want));
    let name_upper: Vec<u8> = name.to_ascii_uppercase();
    match name_upper.as_slice() {
        b"RAPID" => st.rapid_next = true,
        b"FEDRAT" => {
            st.rapid_next = false;
            if st.units.is_none() {
                st.units = units_from_feed_keyword(keyword);
            }
        }
        b"UNITS" | b"UNIT" => {
            st.units = if keyword_is(b"MM") {
                Some(Units::Mm)
            } else if keyword_is(b"INCHES") || keyword_is(b"INCH") {
                Some(Units::Inch)
            } else {
                return Err(st.err_invalid(
                    args_start,
                    "UNITS/ (NX) or UNIT/ (APT) takes MM, INCH or INCHES".into(),
                ));
            };
        }
        b"TOOL PATH" => {
            st.open_path = Some(st.rec_line);
            st.ended = false;
        }
        b"END-OF-PATH" => {
            st.open_path = None;
            st.ended = true;
        }
        b"MSYS" => msys(st, start, &args)?,
        b"TLDATA" | b"PAINT" | b"LOAD" | b"SELECT" | b"SPINDL" | b"COOLNT" | b"CUTTER"
        | b"MULTAX" | b"PPRINT" | b"INSERT" | b"PARTNO" | b"MACHIN" | b"OPSKIP" | b"OPSTOP"
        | b"STOP" | b"END" | b"FINI" | b"DELAY" | b"AUXFUN" | b"SEQNO" | b"CLRSRF" | b"TOOL" => {}
        b"CUTCOM" | b"CYCLE" if keyword_is(b"OFF") => {}
        b"CUTCOM" => {
            return Err(st.err_unsupported(
                start,
                "cutter compensation changes the path; output compensated CL data",
            ))
        }
        b"CYCLE" => {
            return Err(
                st.err_unsupported(start, "cycles are not executed; output them as GOTO moves")
            )
        }
        b"CIRCLE" | b"MOVARC" => {
            return Err(st.err_unsupported(
                start,
                "circular moves are not implemented; output linear GOTO moves",
            ))
        }
        b"GOHOME" => {
            return Err(st.err_unsupported(start, "the home position is not known to the importer"))
        }
        b"ROTABL" | b"ROTATE" | b"ROTHED" | b"TRANS" | b"COPY" | b"INDEX" | b"TRACUT"
        | b"REFSYS" | b"MODE" => {
            return Err(st.err_unsupported(
                start,
                "this record transforms the following motion; output plain GOTO moves",
            ))
        }
        _ => st.warn(start, "unknown record ignored".into()),
    }
    Ok(end)
}

fn units_from_feed_keyword(keyword: Option<&[u8]>) -> Option<Units> {
    let k = keyword?;
    if k.eq_ignore_ascii_case(b"MMPM") || k.eq_ignore_ascii_case(b"MMPR") {
        Some(Units::Mm)
    } else if k.eq_ignore_ascii_case(b"IPM") || k.eq_ignore_ascii_case(b"IPR") {
        Some(Units::Inch)
    } else {
        None
    }
}

fn skip_to_eol(bytes: &[u8], i: usize) -> usize {
    bytes[i..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(bytes.len(), |k| i + k)
}

/// Skips blanks, `$$` comments and `$` continuations (which move to the next line).
fn skip_filler(st: &mut State<'_>, mut i: usize) -> usize {
    let bytes = st.bytes;
    loop {
        match bytes.get(i) {
            Some(&b) if is_blank(b) => i += 1,
            Some(b'$') if bytes.get(i + 1) == Some(&b'$') => return skip_to_eol(bytes, i),
            Some(b'$') => {
                // continuation: the record goes on on the next line
                let eol = skip_to_eol(bytes, i);
                if eol >= bytes.len() {
                    return eol;
                }
                i = eol + 1;
                st.line = st.line.saturating_add(1);
                st.line_start = i;
            }
            _ => return i,
        }
    }
}

/// Comma-separated numbers up to the end of the record.
fn numbers(st: &mut State<'_>, mut i: usize, record_start: usize) -> Result<(Args, usize)> {
    let bytes = st.bytes;
    let mut args = Args::default();
    i = skip_filler(st, i);
    if matches!(bytes.get(i), None | Some(b'\n')) {
        return Err(st.err_syntax(record_start, "numbers after the record name"));
    }
    loop {
        i = skip_filler(st, i);
        let at = i;
        let Some(v) = parse_number(bytes, &mut i, true) else {
            return Err(st.err_syntax(at, "a number"));
        };
        if !v.is_finite() {
            return Err(st.err_invalid(at, "the number is too large".into()));
        }
        if args.count == args.numbers.len() {
            args.too_many = true;
        } else {
            args.numbers[args.count] = v;
            args.count += 1;
        }
        i = skip_filler(st, i);
        match bytes.get(i) {
            Some(b',') => i += 1,
            None | Some(b'\n') => return Ok((args, i)),
            Some(_) => return Err(st.err_syntax(i, "`,` or the end of the record")),
        }
    }
}

/// Comma-separated numbers and keywords; keywords other than the first are not kept.
fn mixed_args(st: &mut State<'_>, mut i: usize) -> Result<(Args, usize)> {
    let bytes = st.bytes;
    let mut args = Args::default();
    loop {
        i = skip_filler(st, i);
        match bytes.get(i) {
            None | Some(b'\n') => return Ok((args, i)),
            Some(b',') => {
                i += 1;
                continue;
            }
            _ => {}
        }
        let at = i;
        if let Some(v) = parse_number(bytes, &mut i, true) {
            if args.count < args.numbers.len() {
                args.numbers[args.count] = v;
                args.count += 1;
            } else {
                args.too_many = true;
            }
        } else {
            // A keyword or free text (TOOL PATH names, PPRINT text): up to ',' or EOL.
            while let Some(&b) = bytes.get(i) {
                if b == b',' || b == b'\n' || (b == b'$' && bytes.get(i + 1) == Some(&b'$')) {
                    break;
                }
                i += 1;
            }
            let mut end = i;
            while end > at && is_blank(bytes[end - 1]) {
                end -= 1;
            }
            if args.first_keyword.is_none() {
                args.first_keyword = Some((at, end));
            }
        }
        i = skip_filler(st, i);
        match bytes.get(i) {
            Some(b',') => i += 1,
            None | Some(b'\n') => return Ok((args, i)),
            Some(_) => {
                // text after a number without a comma, e.g. "12 AB": read as free text
                while let Some(&b) = bytes.get(i) {
                    if b == b',' || b == b'\n' {
                        break;
                    }
                    i += 1;
                }
            }
        }
    }
}

fn motion(st: &mut State<'_>, start: usize, args: &Args, relative: bool) -> Result<()> {
    if args.too_many || !(args.count == 3 || args.count == 6) {
        return Err(st.err_syntax(start, "3 values x,y,z or 6 values x,y,z,i,j,k"));
    }
    resolve_units(st, start);
    let s = st.scale();
    let a = &args.numbers;
    let mut tip = Vector3::new(a[0] * s, a[1] * s, a[2] * s);
    if relative {
        let Some(last) = st.last_tip_msys_mm else {
            return Err(st.err_invalid(start, "GODLTA/ before any absolute position".into()));
        };
        tip += last;
    }
    if args.count == 6 {
        let v = Vector3::new(a[3], a[4], a[5]);
        let norm = v.norm();
        if !norm.is_finite() || norm <= MIN_AXIS_NORM {
            return Err(st.err_invalid(start, "the tool axis i,j,k is a zero vector".into()));
        }
        st.axis_msys = v / norm;
    }
    st.last_tip_msys_mm = Some(tip);
    let (r, t) = st.workpiece_from_msys;
    let print = !st.rapid_next;
    st.rapid_next = false;
    st.poses.push(ToolPose {
        tip_in_workpiece_mm: r * tip + t,
        axis_in_workpiece: r * st.axis_msys,
        print,
        source_line: st.rec_line,
    });
    Ok(())
}

/// Settles the units before the first value that needs them: the first `UNITS/`,
/// `UNIT/` or `FEDRAT/` unit from `start` on, else millimetres with a warning.
fn resolve_units(st: &mut State<'_>, start: usize) {
    if st.units.is_none() {
        st.units = look_ahead_units(st.bytes, start);
        if st.units.is_none() {
            st.units = Some(Units::Mm);
            st.warn(
                start,
                "no UNITS/ (UNIT/) or FEDRAT/ unit in the file; millimetres assumed".into(),
            );
        }
    }
}

/// The unit of the first UNITS/ (UNIT/) or FEDRAT/ record after `from`, if any.
fn look_ahead_units(bytes: &[u8], from: usize) -> Option<Units> {
    let rest = &bytes[from..];
    let mut k = 0;
    while k < rest.len() {
        let line_end = rest[k..]
            .iter()
            .position(|&c| c == b'\n')
            .map_or(rest.len(), |e| k + e);
        let line = rest[k..line_end].trim_ascii_start();
        let unit_arg = if line.len() > 6 && line[..6].eq_ignore_ascii_case(b"UNITS/") {
            Some(&line[6..])
        } else if line.len() > 5 && line[..5].eq_ignore_ascii_case(b"UNIT/") {
            Some(&line[5..])
        } else {
            None
        };
        if let Some(arg) = unit_arg {
            let arg = arg.trim_ascii();
            if arg.len() >= 2 && arg[..2].eq_ignore_ascii_case(b"MM") {
                return Some(Units::Mm);
            }
            if arg.len() >= 4 && arg[..4].eq_ignore_ascii_case(b"INCH") {
                return Some(Units::Inch);
            }
        }
        if line.len() > 7 && line[..7].eq_ignore_ascii_case(b"FEDRAT/") {
            let arg = line[7..].trim_ascii_start();
            let word_end = arg
                .iter()
                .position(|&c| c == b',' || c.is_ascii_whitespace())
                .unwrap_or(arg.len());
            if let Some(u) = units_from_feed_keyword(Some(&arg[..word_end])) {
                return Some(u);
            }
        }
        k = line_end + 1;
    }
    None
}

fn msys(st: &mut State<'_>, start: usize, args: &Args) -> Result<()> {
    if args.count != 9 || args.too_many {
        return Err(st.err_syntax(start, "9 values: origin x,y,z, X axis i,j,k, Y axis i,j,k"));
    }
    // The origin is in the file's length unit: settle it first (it may be given later).
    resolve_units(st, start);
    let a = &args.numbers;
    let origin = Vector3::new(a[0], a[1], a[2]) * st.scale();
    let x = Vector3::new(a[3], a[4], a[5]);
    let y = Vector3::new(a[6], a[7], a[8]);
    let (nx, ny) = (x.norm(), y.norm());
    if (nx - 1.0).abs() > 1e-3 || (ny - 1.0).abs() > 1e-3 || (x.dot(&y) / (nx * ny)).abs() > 1e-3 {
        return Err(st.err_invalid(
            start,
            "the MSYS X and Y axes must be orthogonal unit vectors".into(),
        ));
    }
    let x = x / nx;
    let y = (y - x * x.dot(&y)).normalize();
    let z = x.cross(&y);
    st.workpiece_from_msys = (Matrix3::from_columns(&[x, y, z]), origin);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<ClsfPath> {
        parse_clsf("t.cls", s.as_bytes())
    }

    #[test]
    fn reads_an_nx_file() {
        let p = parse(
            "TOOL PATH/PRINT,TOOL,UV_HEAD\nTLDATA/MILL,53.9500,0.0000,2.0000,0.0000,0.0000\n\
             MSYS/0.0000,0.0000,0.0000,1.0000000,0.0000000,0.0000000,0.0000000,1.0000000,0.0000000\n\
             $$ centerline data\nPAINT/PATH\nPAINT/SPEED,10\nLOAD/TOOL,1\nRAPID\nGOTO/1.0,2.0,30.0,0.0,0.0,1.0\n\
             FEDRAT/MMPM,2000.0000\nGOTO/1.0,2.0,3.0  $$ down\nGOTO/4.0,2.0,3.0,0.6,0.0,0.8\nGOTO/5,2,3\n\
             PAINT/SPEED,1\nEND-OF-PATH\n",
        )
        .unwrap();
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        assert_eq!(p.poses.len(), 4);
        assert!(!p.poses[0].print);
        assert!(p.poses[1].print);
        assert_eq!(p.poses[1].source_line, 11);
        assert_eq!(p.poses[3].axis_in_workpiece, Vector3::new(0.6, 0.0, 0.8));
        assert_eq!(p.poses[3].tip_in_workpiece_mm, Vector3::new(5.0, 2.0, 3.0));
    }

    #[test]
    fn units_msys_continuation_and_godlta() {
        let p =
            parse("UNITS/INCHES\nMSYS/1,0,0,0,1,0,-1,0,0\nGOTO/1,0,0,$\n 1,0,0\nGODLTA/0,1,0\n")
                .unwrap();
        // MSYS X axis = workpiece +Y, Y axis = workpiece −X, origin (25.4, 0, 0).
        let p0 = p.poses[0];
        assert!((p0.tip_in_workpiece_mm - Vector3::new(25.4, 25.4, 0.0)).norm() < 1e-12);
        assert!((p0.axis_in_workpiece - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        assert_eq!(p0.source_line, 3);
        let p1 = p.poses[1];
        assert!((p1.tip_in_workpiece_mm - Vector3::new(0.0, 25.4, 0.0)).norm() < 1e-12);
        assert_eq!(p1.source_line, 5);
    }

    #[test]
    fn units_from_feed_and_default() {
        let p = parse("GOTO/1,0,0\nFEDRAT/IPM,10\nGOTO/2,0,0\n").unwrap();
        assert_eq!(p.poses[1].tip_in_workpiece_mm.x, 50.8);
        let p = parse("GOTO/1,0,0\n").unwrap();
        assert_eq!(p.warnings.len(), 1);
    }

    #[test]
    fn unknown_records_warn_with_line() {
        let p = parse("GOTO/1,0,0\nFOO/1,2\nBAR\n").unwrap();
        let lines: Vec<u32> = p.warnings.iter().map(|w| w.line).collect();
        assert!(lines.contains(&2) && lines.contains(&3), "{:?}", p.warnings);
    }

    #[test]
    fn rejections_name_line_column_and_text() {
        let cases: &[(&str, &str)] = &[
            ("GOTO/1,2\n", "t.cls:1:1: syntax error at `GOTO/1,2`"),
            ("GOTO/1,2,x\n", "t.cls:1:10: syntax error at `x`"),
            (
                "\n  CIRCLE/0,0,0,0,0,1,5\n",
                "t.cls:2:3: `CIRCLE/0,0,0,0,0,1,5` is not supported",
            ),
            (
                "GOTO/0,0,0,0,0,0\n",
                "t.cls:1:1: invalid `GOTO/0,0,0,0,0,0`",
            ),
            ("MSYS/0,0,0,1,0,0,1,0,0\n", "t.cls:1:1: invalid `MSYS"),
            ("GODLTA/1,0,0\n", "t.cls:1:1: invalid `GODLTA"),
            ("/1,2\n", "t.cls:1:1: syntax error"),
            ("GOTO/1 2 3\n", "t.cls:1:8: syntax error"),
            ("GO*TO/1,2,3\n", "t.cls:1:1: syntax error"),
            ("GOTO/\n", "t.cls:1:1: syntax error"),
            ("GOTO/1e999,0,0\n", "t.cls:1:6: invalid"),
        ];
        for (input, want) in cases {
            let got = parse(input).unwrap_err().to_string();
            assert!(
                got.starts_with(want),
                "input {input:?}: got {got:?}, want {want:?}"
            );
        }
    }

    #[test]
    fn msys_before_units_is_scaled_by_the_later_units() {
        // MSYS origin (1, 2, 3) in, UNITS/INCHES after it: the origin is 25.4·(1, 2, 3) mm.
        // (Scaled before the units were known it was left at (1, 2, 3) mm.)
        let p = parse("MSYS/1,2,3,1,0,0,0,1,0\nUNITS/INCHES\nGOTO/1,0,0\n").unwrap();
        let want = Vector3::new(2.0, 2.0, 3.0) * 25.4;
        assert!(
            (p.poses[0].tip_in_workpiece_mm - want).norm() < 1e-12,
            "{:?}",
            p.poses[0]
        );
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        // NX order (MSYS, then FEDRAT/IPM deciding the units) as well
        let p = parse("MSYS/1,0,0,1,0,0,0,1,0\nFEDRAT/IPM,10\nGOTO/0,0,0\n").unwrap();
        assert_eq!(p.poses[0].tip_in_workpiece_mm, Vector3::new(25.4, 0.0, 0.0));
    }

    #[test]
    fn apt_unit_inch_is_read_as_inch() {
        let p = parse("PARTNO/BRACKET\nUNIT/INCH\nGOTO/1,2,3\nFINI\n").unwrap();
        let want = Vector3::new(1.0, 2.0, 3.0) * 25.4;
        assert!((p.poses[0].tip_in_workpiece_mm - want).norm() < 1e-12);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        let p = parse("GOTO/1,2,3\nUNIT/MM\n").unwrap();
        assert_eq!(p.poses[0].tip_in_workpiece_mm, Vector3::new(1.0, 2.0, 3.0));
        assert!(parse("UNIT/FEET\n").is_err());
    }

    #[test]
    fn end_of_path_footer_and_missing_end_are_warnings() {
        let p = parse(
            "TOOL PATH/A,TOOL,T1\nUNITS/MM\nGOTO/1,2,3\nEND-OF-PATH\n$$ ok\n  Total time = 1:02 min\n=== NX listing ===\n",
        )
        .unwrap();
        assert_eq!(p.poses.len(), 1);
        assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
        assert_eq!((p.warnings[0].line, p.warnings[0].col), (6, 3));
        assert!(p.warnings[0].message.contains("after END-OF-PATH"));
        // several tool paths in one file are all read
        let p = parse(
            "TOOL PATH/A\nUNITS/MM\nGOTO/1,2,3\nEND-OF-PATH\nTOOL PATH/B\nGOTO/4,5,6\nEND-OF-PATH\n",
        )
        .unwrap();
        assert_eq!(p.poses.len(), 2);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        // cut at a record boundary: a warning naming the last line
        let p = parse("TOOL PATH/A\nUNITS/MM\nGOTO/1,2,3\nGOTO/4,5,6\n\n").unwrap();
        assert_eq!(p.poses.len(), 2);
        assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
        assert_eq!(p.warnings[0].line, 4);
        assert!(p.warnings[0]
            .message
            .contains("no END-OF-PATH for the TOOL PATH/ of line 1"));
        assert!(p.warnings[0].message.contains("last record is on line 4"));
    }
}

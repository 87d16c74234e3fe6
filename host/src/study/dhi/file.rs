//! DHI answer files, wide or long, read through the one table reader.

use super::items::{ITEM_SUBSCALE, N_ITEMS};
use super::score::{ranges, score_items, DhiScore, Item};
use super::{input_err, DhiError, Scale, SeverityBands};
use crate::table::{self, parse_decimal, Options, TableError};
use serde::Serialize;
use std::collections::HashMap;
use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Which layout a file had.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// One row per participant, one column per item.
    Wide,
    /// One row per (participant, item) answer.
    Long,
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Wide => "wide",
            Self::Long => "long",
        })
    }
}

/// The scores of a file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScoredFile {
    /// One per participant, in file order (long layout: order of first appearance).
    pub scores: Vec<DhiScore>,
    pub layout: Layout,
    /// Ignored columns, participants left unscored, an empty file.
    pub warnings: Vec<String>,
}

/// Header names of the id column (compared after [`header_key`]).
const ID_NAMES: [&str; 5] = ["id", "participant", "participantid", "subject", "subjectid"];
/// Header names of the long layout's item column.
const ITEM_NAMES: [&str; 4] = ["item", "itemnumber", "itemno", "question"];
/// Header names of the long layout's answer column.
const ANSWER_NAMES: [&str; 4] = ["answer", "response", "value", "score"];

const EXPECTED_HEADER: &str = "expected an id column (id, participant, participant_id, \
    subject) and either, wide, 25 item columns (dhi1..dhi25, DHI_1, q1, item_01, P1/E2/F3 \
    or 1..25) or, long, an item column (item) and an answer column (answer, response, \
    value or score)";

/// Reads and scores a DHI file; see the module docs for the layouts.
pub fn score_file(
    path: &Path,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let text = table::read_text(path).map_err(|e| table_error(e, &path.display().to_string()))?;
    score_str(&text, &path.display().to_string(), scale, bands)
}

/// [`score_file`] from any reader; `name` names it in messages.
pub fn score_reader<R: Read>(
    mut reader: R,
    name: &str,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|source| DhiError::Read {
            path: PathBuf::from(name),
            source,
        })?;
    let text = table::text_of(Path::new(name), bytes).map_err(|e| table_error(e, name))?;
    score_str(&text, name, scale, bands)
}

/// [`score_file`] on text; `name` names it in messages.
pub fn score_str(
    text: &str,
    name: &str,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<ScoredFile, DhiError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let (header, rows) = read_rows(text, name)?;
    let cols = analyse_header(&header, name)?;
    let scores = match cols.layout {
        HeaderLayout::Wide(items) => score_wide(&rows, name, cols.id, &items, scale, bands)?,
        HeaderLayout::Long { item, answer } => {
            score_long(&rows, name, cols.id, item, answer, scale, bands)?
        }
    };
    let warnings = file_warnings(name, &header, &cols, &scores);
    let layout = match cols.layout {
        HeaderLayout::Wide(_) => Layout::Wide,
        HeaderLayout::Long { .. } => Layout::Long,
    };
    Ok(ScoredFile {
        scores,
        layout,
        warnings,
    })
}

/// Ignored columns, an empty file, participants left unscored.
fn file_warnings(name: &str, header: &Row, cols: &Columns, scores: &[DhiScore]) -> Vec<String> {
    let mut warnings = Vec::new();
    if !cols.ignored.is_empty() {
        let list: Vec<String> = cols
            .ignored
            .iter()
            .map(|&c| format!("`{}` (column {})", header.fields[c], c + 1))
            .collect();
        warnings.push(format!(
            "{name}: ignored columns not used for the DHI: {}",
            list.join(", ")
        ));
    }
    if scores.is_empty() {
        warnings.push(format!(
            "{name}: the file has a header but no participant rows"
        ));
    }
    let unscored: Vec<&str> = scores
        .iter()
        .filter(|s| s.total.is_none())
        .map(|s| s.id.as_str())
        .collect();
    if !unscored.is_empty() {
        const SHOWN: usize = 20;
        let mut list = unscored[..unscored.len().min(SHOWN)].join(", ");
        if unscored.len() > SHOWN {
            list.push_str(&format!(", ... ({} more)", unscored.len() - SHOWN));
        }
        warnings.push(format!(
            "{name}: {} of {} participants have no DHI score because of missing or \
             invalid answers (see missing_reason): {list}",
            unscored.len(),
            scores.len()
        ));
    }
    warnings
}

/// A table error as a DHI error; an empty file says what a DHI file needs.
fn table_error(e: TableError, name: &str) -> DhiError {
    match e {
        TableError::Empty { .. } => input_err(
            name,
            None,
            format!("the file is empty: {EXPECTED_HEADER}"),
            "check that the right file was given and saved completely",
        ),
        other => DhiError::Table(other),
    }
}

/// A CSV record and its 1-based line.
struct Row {
    line: usize,
    fields: Vec<String>,
}

/// The header and the rows, each with the header's number of fields.
fn read_rows(text: &str, name: &str) -> Result<(Row, Vec<Row>), DhiError> {
    let path = Path::new(name);
    let mut reader =
        table::Reader::new(path, text, 1, Options::default()).map_err(|e| table_error(e, name))?;
    let header = Row {
        line: reader.header_line(),
        fields: reader.headers().to_vec(),
    };
    let mut rows = Vec::new();
    while let Some((line, rec)) = reader.next_row().map_err(|e| table_error(e, name))? {
        rows.push(Row {
            line,
            fields: rec.iter().map(str::to_string).collect(),
        });
    }
    Ok((header, rows))
}

/// A header name, lower case, without spaces, `_`, `-` and `.`: `DHI_01` -> `dhi01`.
fn header_key(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, ' ' | '_' | '-' | '.'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// The item number of an item name (`dhi7`, `DHI_07`, `q7`, `item_07`, `F7`, `7`):
/// `None` if it does not look like one, `Err` if it does but is not a DHI item.
fn parse_item_name(name: &str) -> Option<Result<u8, String>> {
    let key = header_key(name);
    let rest = key.strip_prefix("dhi").unwrap_or(&key);
    let (letter, digits) = match rest.strip_prefix("item").or_else(|| rest.strip_prefix('q')) {
        Some(d) => (None, d),
        None => match rest.chars().next() {
            Some(c @ ('p' | 'f' | 'e')) => (Some(c), &rest[1..]),
            _ => (None, rest),
        },
    };
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: u32 = digits.parse().unwrap_or(u32::MAX);
    if !(1..=N_ITEMS as u32).contains(&n) {
        return Some(Err(format!(
            "`{name}` is not a DHI item: the items are numbered 1-{N_ITEMS}"
        )));
    }
    let n = n as u8;
    let sub = ITEM_SUBSCALE[usize::from(n) - 1];
    if let Some(l) = letter {
        if l.to_ascii_uppercase() != sub.letter() {
            return Some(Err(format!(
                "`{name}` says item {n} is {}, but item {n} is {} ({}{n}); names with a \
                 P/F/E letter must carry the item's number in the full 1-25 inventory, \
                 not its place in the subscale",
                match l {
                    'p' => "physical",
                    'f' => "functional",
                    _ => "emotional",
                },
                sub.name(),
                sub.letter()
            )));
        }
    }
    Some(Ok(n))
}

enum HeaderLayout {
    /// Column of each item, item 1 first.
    Wide([usize; N_ITEMS]),
    Long {
        item: usize,
        answer: usize,
    },
}

struct Columns {
    id: usize,
    layout: HeaderLayout,
    ignored: Vec<usize>,
}

fn found_columns(header: &Row) -> String {
    const SHOWN: usize = 40;
    let mut s = header
        .fields
        .iter()
        .take(SHOWN)
        .map(|f| format!("`{f}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if header.fields.len() > SHOWN {
        s.push_str(&format!(", ... ({} more)", header.fields.len() - SHOWN));
    }
    s
}

/// The header's columns sorted by role, before the layout is decided.
struct Roles {
    ids: Vec<usize>,
    item_cols: [Option<usize>; N_ITEMS],
    n_item_cols: usize,
    long_item: Vec<usize>,
    long_answer: Vec<usize>,
    others: Vec<usize>,
}

/// Which role each header name has: id, item number (wide), item or answer (long).
fn column_roles(header: &Row, name: &str) -> Result<Roles, DhiError> {
    let at = Some(header.line);
    let mut ids = Vec::new();
    let mut item_cols: [Option<usize>; N_ITEMS] = [None; N_ITEMS];
    let mut n_item_cols = 0;
    let mut long_item = Vec::new();
    let mut long_answer = Vec::new();
    let mut others = Vec::new();
    for (c, field) in header.fields.iter().enumerate() {
        let key = header_key(field);
        if ID_NAMES.contains(&key.as_str()) {
            ids.push(c);
        } else if ITEM_NAMES.contains(&key.as_str()) {
            long_item.push(c);
        } else if ANSWER_NAMES.contains(&key.as_str()) {
            long_answer.push(c);
        } else if let Some(item) = parse_item_name(field) {
            let item = item.map_err(|m| {
                input_err(
                    name,
                    at,
                    format!("column {}: {m}", c + 1),
                    "name the item columns dhi1..dhi25 (or q1, item_01, P1/E2/F3 with the \
                     item's own number) and other columns without a number",
                )
            })?;
            let slot = &mut item_cols[usize::from(item) - 1];
            if let Some(prev) = *slot {
                return Err(input_err(
                    name,
                    at,
                    format!(
                        "item {item} has two columns: `{}` (column {}) and `{field}` \
                         (column {})",
                        header.fields[prev],
                        prev + 1,
                        c + 1
                    ),
                    "keep one column per item",
                ));
            }
            *slot = Some(c);
            n_item_cols += 1;
        } else {
            others.push(c);
        }
    }
    Ok(Roles {
        ids,
        item_cols,
        n_item_cols,
        long_item,
        long_answer,
        others,
    })
}

fn analyse_header(header: &Row, name: &str) -> Result<Columns, DhiError> {
    let at = Some(header.line);
    let Roles {
        ids,
        item_cols,
        n_item_cols,
        long_item,
        long_answer,
        others,
    } = column_roles(header, name)?;
    let found = found_columns(header);
    let id = match ids.as_slice() {
        [] => {
            return Err(input_err(
                name,
                at,
                format!("no participant id column: found columns {found}; {EXPECTED_HEADER}"),
                "name the participant column `id` (or participant, participant_id, \
                 subject)",
            ))
        }
        [c] => *c,
        [a, b, ..] => {
            return Err(input_err(
                name,
                at,
                format!(
                    "two id columns: `{}` (column {}) and `{}` (column {})",
                    header.fields[*a],
                    a + 1,
                    header.fields[*b],
                    b + 1
                ),
                "rename or remove one of them so that one column identifies the \
                 participant",
            ))
        }
    };
    let long_complete = !long_item.is_empty() && !long_answer.is_empty();
    if n_item_cols > 0 && long_complete {
        return Err(input_err(
            name,
            at,
            format!(
                "the header has both item-number columns (wide layout) and item and \
                 answer columns (long layout): found columns {found}"
            ),
            "use one layout: either one column per item, or the columns id, item, \
             answer",
        ));
    }
    if n_item_cols > 0 {
        let missing: Vec<usize> = (0..N_ITEMS)
            .filter(|&i| item_cols[i].is_none())
            .map(|i| i + 1)
            .collect();
        if !missing.is_empty() {
            return Err(input_err(
                name,
                at,
                format!(
                    "the header has columns for {n_item_cols} of the {N_ITEMS} DHI items; \
                     no column for item{} {}: found columns {found}",
                    if missing.len() > 1 { "s" } else { "" },
                    ranges(&missing)
                ),
                "a wide file needs all 25 item columns (dhi1..dhi25); add the missing \
                 ones (empty cells are allowed and reported as missing answers)",
            ));
        }
        let items = item_cols.map(|c| c.unwrap_or(0));
        let mut ignored = others;
        ignored.extend(long_item);
        ignored.extend(long_answer);
        ignored.sort_unstable();
        return Ok(Columns {
            id,
            layout: HeaderLayout::Wide(items),
            ignored,
        });
    }
    if long_complete {
        let one = |v: &[usize], what: &str| -> Result<usize, DhiError> {
            match v {
                [c] => Ok(*c),
                _ => Err(input_err(
                    name,
                    at,
                    format!(
                        "{} {what} columns: {}",
                        v.len(),
                        v.iter()
                            .map(|&c| format!("`{}` (column {})", header.fields[c], c + 1))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    format!("a long file needs one {what} column; rename or remove the others"),
                )),
            }
        };
        let item = one(&long_item, "item")?;
        let answer = one(&long_answer, "answer")?;
        return Ok(Columns {
            id,
            layout: HeaderLayout::Long { item, answer },
            ignored: others,
        });
    }
    let what = if !long_item.is_empty() {
        "an item column but no answer column (answer, response, value or score)"
    } else if !long_answer.is_empty() {
        "an answer column but no item column (item)"
    } else {
        "no item columns"
    };
    Err(input_err(
        name,
        at,
        format!(
            "the header is neither the wide nor the long layout, it has {what}: found \
             columns {found}; {EXPECTED_HEADER}"
        ),
        "rename the columns: wide files need id, dhi1..dhi25; long files need id, item, \
         answer",
    ))
}

fn check_id<'a>(row: &'a Row, col: usize, name: &str) -> Result<&'a str, DhiError> {
    let id = row.fields[col].as_str();
    if id.is_empty() {
        return Err(input_err(
            name,
            Some(row.line),
            format!("the participant id (column {}) is empty", col + 1),
            "give every row a participant id",
        ));
    }
    Ok(id)
}

/// An answer cell as an [`Item`].
fn read_item(raw: &str, item: usize, line: usize, scale: Scale) -> Item {
    match scale.parse_answer(raw) {
        Ok(Some(p)) => Item::Points(p),
        Ok(None) => Item::NoAnswer(Some(line)),
        Err(why) => Item::Invalid(format!("item {item} answer `{raw}` on line {line} {why}")),
    }
}

fn score_wide(
    rows: &[Row],
    name: &str,
    id_col: usize,
    item_cols: &[usize; N_ITEMS],
    scale: Scale,
    bands: &SeverityBands,
) -> Result<Vec<DhiScore>, DhiError> {
    let mut seen: HashMap<&str, usize> = HashMap::new();
    let mut scores = Vec::with_capacity(rows.len());
    for row in rows {
        let id = check_id(row, id_col, name)?;
        if let Some(prev) = seen.insert(id, row.line) {
            return Err(input_err(
                name,
                Some(row.line),
                format!(
                    "participant `{id}` appears twice: on line {prev} and on line {}",
                    row.line
                ),
                "each participant needs exactly one row in a wide file; remove or rename \
                 the duplicate",
            ));
        }
        let items: Vec<Item> = item_cols
            .iter()
            .enumerate()
            .map(|(i, &c)| read_item(&row.fields[c], i + 1, row.line, scale))
            .collect();
        scores.push(score_items(id, &items, bands));
    }
    Ok(scores)
}

/// Per item, the line and text of its answer in a long file.
type LongAnswers<'a> = [Option<(usize, &'a str)>; N_ITEMS];

fn score_long(
    rows: &[Row],
    name: &str,
    id_col: usize,
    item_col: usize,
    answer_col: usize,
    scale: Scale,
    bands: &SeverityBands,
) -> Result<Vec<DhiScore>, DhiError> {
    // Per participant, in order of first appearance: (line, answer) of each item.
    let mut order: Vec<(&str, LongAnswers)> = Vec::new();
    let mut index: HashMap<&str, usize> = HashMap::new();
    for row in rows {
        let id = check_id(row, id_col, name)?;
        let raw_item = row.fields[item_col].as_str();
        let item_hint = "the item column must hold the DHI item number, 1-25 (also dhi7, q7, \
                         item_07 or P1/E2/F3 style)";
        let item = match parse_item_name(raw_item).or_else(|| {
            // `7.0`, as spreadsheets may write it.
            parse_decimal(raw_item)
                .filter(|v| v.fract() == 0.0 && (1.0..=N_ITEMS as f64).contains(v))
                .map(|v| Ok(v as u8))
        }) {
            Some(Ok(n)) => usize::from(n),
            Some(Err(m)) => {
                return Err(input_err(
                    name,
                    Some(row.line),
                    format!("item column (column {}): {m}", item_col + 1),
                    item_hint,
                ))
            }
            None => {
                return Err(input_err(
                    name,
                    Some(row.line),
                    format!(
                        "item `{raw_item}` (column {}) is not a DHI item number: expected \
                         1-{N_ITEMS}",
                        item_col + 1
                    ),
                    item_hint,
                ))
            }
        };
        let k = *index.entry(id).or_insert_with(|| {
            order.push((id, [None; N_ITEMS]));
            order.len() - 1
        });
        let slot = &mut order[k].1[item - 1];
        if let Some((prev, _)) = *slot {
            return Err(input_err(
                name,
                Some(row.line),
                format!(
                    "participant `{id}` item {item} is given twice: on line {prev} and on \
                     line {}",
                    row.line
                ),
                "each participant needs one row per item in a long file; remove the \
                 duplicate",
            ));
        }
        *slot = Some((row.line, row.fields[answer_col].as_str()));
    }
    Ok(order
        .iter()
        .map(|(id, answers)| {
            let items: Vec<Item> = answers
                .iter()
                .enumerate()
                .map(|(i, a)| match a {
                    None => Item::NoRow,
                    Some((line, raw)) => read_item(raw, i + 1, *line, scale),
                })
                .collect();
            score_items(id, &items, bands)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::dhi::write_scores_csv;
    use crate::study::dhi::testutil::*;
    use crate::study::dhi::*;

    #[test]
    fn wide_and_long_give_the_same_scores() {
        let mut with_missing = numbers(&pt5_mixed());
        with_missing[6] = "NA".into();
        let rows = vec![
            ("P01", numbers(&pt5_mixed())),
            ("P02", numbers(&[4; N_ITEMS])),
            (
                "P03",
                strings(&["Raramente"; N_ITEMS])
                    .into_iter()
                    .enumerate()
                    .map(|(i, s)| {
                        if i < 5 {
                            "Sim, permanentemente".into()
                        } else {
                            s
                        }
                    })
                    .collect(),
            ),
            ("P04", with_missing),
        ];
        let w = score_str(&wide(",", &rows), "w.csv", Scale::Pt5, &thesis()).unwrap();
        let l = score_str(&long(&rows), "l.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(w.layout, Layout::Wide);
        assert_eq!(l.layout, Layout::Long);
        let strip = |f: &ScoredFile| {
            f.scores
                .iter()
                .map(|s| {
                    (
                        s.id.clone(),
                        s.total,
                        s.physical,
                        s.functional,
                        s.emotional,
                        s.severity.clone(),
                        s.answered,
                    )
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(strip(&w), strip(&l));
        assert_eq!(w.scores[0].total, Some(50));
        assert_eq!(w.scores[1].total, Some(100));
        // P03: 5 x 4 + 20 x 1 = 40.
        assert_eq!(w.scores[2].total, Some(40));
        assert_eq!(w.scores[3].total, None);
        assert_eq!(
            w.scores[3].missing_reason.as_deref(),
            Some("item 7 has no answer on line 5")
        );
        // Long: P04 is on lines 77-101, item 7 on line 83.
        assert_eq!(
            l.scores[3].missing_reason.as_deref(),
            Some("item 7 has no answer on line 83")
        );
        assert!(w.warnings[0].contains("1 of 4 participants have no DHI score"));
    }

    #[test]
    fn missing_and_out_of_range_answers() {
        let mut a = numbers(&[1; N_ITEMS]);
        a[6] = "5".into();
        let mut b = numbers(&[2; N_ITEMS]);
        b[2] = String::new();
        b[3] = "NA".into();
        b[4] = ".".into();
        b[10] = "two".into();
        b[19] = String::new();
        let mut rows = vec![("ok", numbers(&[3; N_ITEMS]))];
        // Lines 2 (ok), 3 (blank, skipped)... keep the numbers simple: pad with rows.
        for k in 0..9 {
            rows.push((
                ["r1", "r2", "r3", "r4", "r5", "r6", "r7", "r8", "r9"][k],
                numbers(&[0; N_ITEMS]),
            ));
        }
        rows.push(("bad", a));
        rows.push(("gaps", b));
        rows.push(("empty", vec![String::new(); N_ITEMS]));
        let f = score_str(&wide(",", &rows), "in.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores.len(), 13);
        assert_eq!(f.scores[0].total, Some(75));
        let bad = &f.scores[10];
        assert_eq!(bad.id, "bad");
        assert_eq!(
            (bad.total, bad.physical, bad.severity.as_deref()),
            (None, None, None)
        );
        assert_eq!(bad.answered, 24);
        assert_eq!(
            bad.missing_reason.as_deref(),
            Some("item 7 answer `5` on line 12 is out of range for the pt5 scale (0-4)")
        );
        let gaps = &f.scores[11];
        assert_eq!(gaps.answered, 20);
        assert_eq!(
            gaps.missing_reason.as_deref(),
            Some(
                "items 3-5, 20 have no answer on line 13; item 11 answer `two` on line 13 is \
                 not an answer on the pt5 scale (expected 0-4, never/rarely/sometimes/often/\
                 always or Não, nunca/Raramente/Por vezes/Frequentemente/Sim, permanentemente)"
            )
        );
        let empty = &f.scores[12];
        assert_eq!(empty.answered, 0);
        assert_eq!(
            empty.missing_reason.as_deref(),
            Some("items 1-25 have no answer on line 14")
        );
        // Long layout: rows left out and a bad answer.
        let text = "participant;item;response\nX;1;2\nX;2;9\n";
        let f = score_str(text, "l.csv", Scale::Original, &thesis()).unwrap();
        assert_eq!(f.layout, Layout::Long);
        assert_eq!(f.scores[0].answered, 1);
        assert_eq!(
            f.scores[0].missing_reason.as_deref(),
            Some(
                "item 2 answer `9` on line 3 is out of range for the original scale (0, 2 or 4); \
                 items 3-25 have no row"
            )
        );
    }

    #[test]
    fn text_in_a_numeric_field_on_the_original_scale() {
        let mut a = numbers(&[2; N_ITEMS]);
        a[0] = "2a".into();
        let f = score_str(&wide(",", &[("x", a)]), "t.csv", Scale::Original, &thesis()).unwrap();
        assert_eq!(
            f.scores[0].missing_reason.as_deref(),
            Some(
                "item 1 answer `2a` on line 2 is not an answer on the original scale \
                 (expected 0, 2 or 4, yes/sometimes/no or sim/às vezes/não)"
            )
        );
    }

    #[test]
    fn duplicated_ids() {
        let rows = vec![
            ("A", numbers(&[0; N_ITEMS])),
            ("B", numbers(&[0; N_ITEMS])),
            ("A", numbers(&[4; N_ITEMS])),
        ];
        let e = err_text(score_str(&wide(",", &rows), "d.csv", Scale::Pt5, &thesis()));
        assert_eq!(
            e,
            "d.csv, line 4: participant `A` appears twice: on line 2 and on line 4\n  hint: \
             each participant needs exactly one row in a wide file; remove or rename the \
             duplicate"
        );
        let e = err_text(score_str(
            "id,item,answer\nA,1,0\nA,2,0\nA,1,3\n",
            "d.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with(
                "d.csv, line 4: participant `A` item 1 is given twice: on line 2 and on line 4\n"
            ),
            "{e}"
        );
    }

    #[test]
    fn header_errors() {
        let no_id = wide(",", &[("A", numbers(&[0; N_ITEMS]))]).replacen("id,", "name,", 1);
        let e = err_text(score_str(&no_id, "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.starts_with(
                "h.csv, line 1: no participant id column: found columns `name`, `dhi1`, `dhi2`"
            ),
            "{e}"
        );
        assert!(e.contains("expected an id column (id, participant, participant_id, subject)"));
        assert!(e.contains("hint: name the participant column `id`"));

        let e = err_text(score_str(
            "id,age,sex\n1,30,f\n",
            "h.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with(
                "h.csv, line 1: the header is neither the wide nor the long layout, it has no \
                 item columns: found columns `id`, `age`, `sex`; expected"
            ),
            "{e}"
        );
        let e = err_text(score_str("id,item\n1,3\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(e.contains("an item column but no answer column"), "{e}");

        let e = err_text(score_str(
            "id,dhi1,dhi2,dhi26\n",
            "h.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.contains("column 4: `dhi26` is not a DHI item: the items are numbered 1-25"),
            "{e}"
        );
        let e = err_text(score_str("id,dhi1,dhi2\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.contains(
                "the header has columns for 2 of the 25 DHI items; no column for items 3-25"
            ),
            "{e}"
        );
        let e = err_text(score_str("id,dhi1,q1\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.contains("item 1 has two columns: `dhi1` (column 2) and `q1` (column 3)"),
            "{e}"
        );
        let e = err_text(score_str("id,P1,P2\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(
            e.contains("`P2` says item 2 is physical, but item 2 is emotional (E2)"),
            "{e}"
        );
        let e = err_text(score_str(
            "id,subject,dhi1\n",
            "h.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(e.contains("two id columns: `id` (column 1) and `subject` (column 2)"));
        let e = err_text(score_str("\n\n", "h.csv", Scale::Pt5, &thesis()));
        assert!(e.starts_with("h.csv: the file is empty"), "{e}");
    }

    #[test]
    fn item_header_spellings() {
        let names: Vec<String> = (1..=N_ITEMS as u8)
            .map(|i| match i % 6 {
                0 => format!("DHI_{i}"),
                1 => format!("q{i}"),
                2 => format!("item_{i:02}"),
                3 => format!("{}{i}", ITEM_SUBSCALE[usize::from(i) - 1].letter()),
                4 => format!("{i}"),
                _ => format!("Dhi {i}"),
            })
            .collect();
        let header = format!("Participant_ID,age,{},dhi_total", names.join(","));
        let row = format!("S1,40,{},999", numbers(&pt5_mixed()).join(","));
        let f = score_str(
            &format!("{header}\n{row}\n"),
            "s.csv",
            Scale::Pt5,
            &thesis(),
        )
        .unwrap();
        assert_eq!(f.layout, Layout::Wide);
        assert_eq!(f.scores[0].id, "S1");
        assert_eq!(f.scores[0].total, Some(50));
        assert_eq!(f.scores[0].physical, Some(12));
        assert_eq!(
            f.warnings,
            vec![
                "s.csv: ignored columns not used for the DHI: `age` (column 2), `dhi_total` \
                  (column 28)"
                    .to_string()
            ]
        );
    }

    #[test]
    fn semicolon_bom_crlf() {
        let text = wide(
            ";",
            &[
                ("A", strings(&["Por vezes"; N_ITEMS])),
                ("B", original_mixed()),
            ],
        );
        let text = format!("\u{feff}{}", text.replace('\n', "\r\n"));
        let f = score_str(&text, "s.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores[0].id, "A");
        assert_eq!(f.scores[0].total, Some(50));
        // "yes"/"no" are not pt5 answers: reported, with the line.
        assert!(f.scores[1]
            .missing_reason
            .as_deref()
            .unwrap()
            .starts_with("item 1 answer `no` on line 3 is an answer of the original"));
        let f = score_str(&text, "s.csv", Scale::Original, &thesis()).unwrap();
        assert_eq!(f.scores[1].total, Some(48));
        // Decimal commas with the semicolon delimiter, blank lines, tabs.
        let text = wide(";", &[("C", strings(&["4,0"; N_ITEMS]))]).replace('\n', "\r\n\r\n");
        let f = score_str(&text, "s.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores[0].total, Some(100));
        let text = wide("\t", &[("D", numbers(&[1; N_ITEMS]))]);
        let f = score_str(&text, "s.tsv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.scores[0].total, Some(25));
    }

    #[test]
    fn line_numbers_count_blank_lines_and_crlf() {
        let mut a = numbers(&[0; N_ITEMS]);
        a[24] = "7".into();
        let text = wide(",", &[("A", a)]).replace('\n', "\r\n");
        let text = format!("\r\n{}", text.replacen("\r\n", "\r\n\r\n", 1));
        // Line 1 blank, 2 header, 3 blank, 4 row.
        let f = score_str(&text, "b.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(
            f.scores[0].missing_reason.as_deref(),
            Some("item 25 answer `7` on line 4 is out of range for the pt5 scale (0-4)")
        );
    }

    #[test]
    fn wrong_number_of_fields() {
        let mut text = wide(";", &[("A", numbers(&[0; N_ITEMS]))]);
        text.push_str("B;1;2\n");
        let e = err_text(score_str(&text, "f.csv", Scale::Pt5, &thesis()));
        assert_eq!(
            e,
            "f.csv, line 3: expected 26 fields as in the header (line 1), found 3\n  hint: \
             check for a missing or extra delimiter (semicolon) on that line; a field \
             containing the delimiter must be quoted, and a missing value is an empty field"
        );
        // Rows of empty cells are skipped.
        let text = format!("{},,\n", wide(",", &[("A", numbers(&[0; N_ITEMS]))]));
        assert_eq!(
            score_str(&text, "f.csv", Scale::Pt5, &thesis())
                .unwrap()
                .scores
                .len(),
            1
        );
    }

    #[test]
    fn long_layout_errors_and_item_spellings() {
        let e = err_text(score_str(
            "id,item,answer\nA,26,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with(
                "l.csv, line 2: item column (column 2): `26` is not a DHI item: the items are \
                 numbered 1-25"
            ),
            "{e}"
        );
        let e = err_text(score_str(
            "id,item,answer\nA,0,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(e.contains("`0` is not a DHI item"), "{e}");
        let e = err_text(score_str(
            "id,item,answer\nA,dizzy,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.contains("item `dizzy` (column 2) is not a DHI item number"),
            "{e}"
        );
        let e = err_text(score_str(
            "id,item,answer\n,1,0\n",
            "l.csv",
            Scale::Pt5,
            &thesis(),
        ));
        assert!(
            e.starts_with("l.csv, line 2: the participant id (column 1) is empty"),
            "{e}"
        );
        // Item spellings, quoted Portuguese labels with commas, interleaved participants.
        let mut text = String::from("Subject,Item,Score,visit\n");
        for i in 1..=N_ITEMS {
            text.push_str(&format!("a,dhi{i},\"Não, nunca\",1\n"));
            let sub = ITEM_SUBSCALE[i - 1].letter();
            text.push_str(&format!("b,{sub}{i},\"Sim, permanentemente\",1\n"));
        }
        let f = score_str(&text, "l.csv", Scale::Pt5, &thesis()).unwrap();
        assert_eq!(f.layout, Layout::Long);
        assert_eq!(f.scores.len(), 2);
        assert_eq!((f.scores[0].id.as_str(), f.scores[0].total), ("a", Some(0)));
        assert_eq!(
            (f.scores[1].id.as_str(), f.scores[1].total),
            ("b", Some(100))
        );
        assert!(f.warnings[0].contains("`visit` (column 4)"));
    }

    #[test]
    fn files_and_output() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("dhi.csv");
        let mut bad = numbers(&[2; N_ITEMS]);
        bad[0] = "x".into();
        std::fs::write(
            &input,
            wide(",", &[("P1", numbers(&pt5_mixed())), ("P2", bad)]),
        )
        .unwrap();
        let f = score_file(&input, Scale::Pt5, &thesis()).unwrap();
        let out = dir.path().join("scores.csv");
        write_scores_csv(&out, &f.scores).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("id,total,physical,functional,emotional,severity,answered,missing_reason")
        );
        assert_eq!(lines.next(), Some("P1,50,12,17,21,moderate,25,"));
        let p2 = lines.next().unwrap();
        assert!(
            p2.starts_with("P2,,,,,,24,\"item 1 answer `x` on line 3 is not"),
            "{p2}"
        );

        let e = score_file(&dir.path().join("nope.csv"), Scale::Pt5, &thesis())
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope.csv: cannot read the file"), "{e}");
        let e = write_scores_csv(&dir.path().join("no/such/dir.csv"), &f.scores)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot write the file"), "{e}");

        std::fs::write(&input, b"id,dhi1\nA,n\xe3o\n").unwrap();
        let e = score_file(&input, Scale::Pt5, &thesis())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("dhi.csv, line 2: the file is not UTF-8 text"),
            "{e}"
        );

        let f = score_reader(
            "id,item,answer\n".as_bytes(),
            "empty.csv",
            Scale::Pt5,
            &thesis(),
        )
        .unwrap();
        assert!(f.scores.is_empty());
        assert_eq!(
            f.warnings,
            vec!["empty.csv: the file has a header but no participant rows".to_string()]
        );
    }
}

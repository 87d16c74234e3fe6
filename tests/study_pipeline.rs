//! The PA/dizziness study end to end, as a researcher runs it: `vestib synth cohort`
//! (the bundled `recordings/study/` reproduces from its command), `vestib epochs` ->
//! `vestib dhi` -> `vestib study`, and `vestib stats` on any CSV.
//!
//! The references are independent of the pipeline under test: the cohort's
//! `truth.csv` (what the generator drew, before any file was written or read), and
//! statsmodels 0.15.0 / SciPy 1.17.1 output on the Spector & Mazzeo data
//! (`tests/fixtures/stats/spector.json`, made by `tests/peer/stats_fixtures.py`).

use crate::util::{recording, run_vestib, workspace_root};
use serde_json::Value;
use std::path::{Path, PathBuf};
use vestib::table::Table;

fn ok(dir: &Path, args: &[&str]) -> String {
    let out = run_vestib(dir, args);
    assert!(
        out.status.success(),
        "vestib {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn fails(dir: &Path, args: &[&str]) -> String {
    let out = run_vestib(dir, args);
    assert!(!out.status.success(), "vestib {args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs().max(1e-300) || (a - b).abs() < 1e-12,
        "{what}: {a} vs {b} (relative {:.2e})",
        (a - b).abs() / b.abs()
    );
}

fn spector() -> Value {
    let p = workspace_root().join("tests/fixtures/stats/spector.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn write_spector_csv(dir: &Path) -> PathBuf {
    let f = spector();
    let d = &f["data"];
    let col = |k: &str| d[k].as_array().unwrap().clone();
    let (gpa, tuce, psi, grade) = (col("GPA"), col("TUCE"), col("PSI"), col("GRADE"));
    let mut text = String::from("GPA,TUCE,PSI,GRADE\n");
    for i in 0..gpa.len() {
        text.push_str(&format!("{},{},{},{}\n", gpa[i], tuce[i], psi[i], grade[i]));
    }
    let p = dir.join("spector.csv");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn stats_logit_json_equals_statsmodels_on_spector() {
    let dir = tempfile::tempdir().unwrap();
    write_spector_csv(dir.path());
    let out = ok(
        dir.path(),
        &[
            "stats",
            "logit",
            "spector.csv",
            "--x",
            "GPA,TUCE,PSI",
            "--y",
            "GRADE",
            "--json",
        ],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let f = spector();
    let want = &f["logit"];
    let names = ["GPA", "TUCE", "PSI", "const"];
    assert_eq!(v["n"], 32);
    for (i, c) in v["coefficients"].as_array().unwrap().iter().enumerate() {
        assert_eq!(c["name"], names[i]);
        let g = |k: &str| c[k].as_f64().unwrap();
        let w = |k: &str| want[k][i].as_f64().unwrap();
        close(g("b"), w("params"), 1e-8, "b");
        close(g("se"), w("bse"), 1e-8, "se");
        close(g("p"), w("pvalues"), 1e-8, "p");
        close(g("wald"), w("z").powi(2), 1e-8, "wald");
        close(g("odds_ratio"), w("odds_ratio"), 1e-8, "odds ratio");
        close(g("ci_low"), w("or_ci_low"), 1e-8, "ci low");
        close(g("ci_high"), w("or_ci_high"), 1e-8, "ci high");
    }
    for k in ["minus2ll", "cox_snell_r2", "nagelkerke_r2"] {
        close(v[k].as_f64().unwrap(), want[k].as_f64().unwrap(), 1e-8, k);
    }
    let hl = &f["hosmer_lemeshow"];
    close(
        v["hosmer_lemeshow"]["chi2"].as_f64().unwrap(),
        hl["chi2"].as_f64().unwrap(),
        1e-8,
        "HL chi2",
    );
    assert_eq!(v["hosmer_lemeshow"]["df"], hl["df"]);

    // The same fit as SPSS tables.
    let text = ok(
        dir.path(),
        &[
            "stats",
            "logit",
            "spector.csv",
            "--x",
            "GPA,TUCE,PSI",
            "--y",
            "GRADE",
        ],
    );
    assert!(text.contains("Variables in the Equation"), "{text}");
    assert!(text.contains("Hosmer and Lemeshow Test"), "{text}");
    // GPA: B 2.826, S.E. 1.263 (statsmodels: 2.8261, 1.2629).
    assert!(text.contains("2.826") && text.contains("1.263"), "{text}");
}

#[test]
fn stats_spearman_and_chi2_json_keys_and_values() {
    let dir = tempfile::tempdir().unwrap();
    write_spector_csv(dir.path());
    let out = ok(
        dir.path(),
        &[
            "stats",
            "spearman",
            "spector.csv",
            "--x",
            "GPA",
            "--y",
            "TUCE",
            "--json",
        ],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let f = spector();
    let want = f["spearman"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "GPA~TUCE")
        .unwrap()
        .clone();
    assert_eq!(v["n"], 32);
    close(
        v["r"].as_f64().unwrap(),
        want["r"].as_f64().unwrap(),
        1e-8,
        "r",
    );
    close(
        v["p"].as_f64().unwrap(),
        want["p"].as_f64().unwrap(),
        1e-8,
        "p",
    );

    let out = ok(
        dir.path(),
        &[
            "stats",
            "chi2",
            "spector.csv",
            "--x",
            "PSI",
            "--y",
            "GRADE",
            "--json",
        ],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    for k in ["chi2", "df", "p", "yates_chi2", "yates_p", "fisher_p"] {
        assert!(v[k].is_number(), "{k} in {v}");
    }
    // PSI x GRADE: [[15, 3], [6, 8]] -> Pearson chi2 by hand:
    // N (ad - bc)^2 / (row and column totals) = 32 (120 - 18)^2 / (18 * 14 * 21 * 11).
    let by_hand = 32.0 * (15.0f64 * 8.0 - 3.0 * 6.0).powi(2) / (18.0 * 14.0 * 21.0 * 11.0);
    close(v["chi2"].as_f64().unwrap(), by_hand, 1e-12, "chi2 by hand");
    assert_eq!(v["df"], 1);
}

#[test]
fn stats_errors_name_the_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.csv"),
        "id,x,y\nA,1,0\nB,two,1\nC,3,1\n",
    )
    .unwrap();
    let e = fails(
        dir.path(),
        &["stats", "logit", "bad.csv", "--x", "x", "--y", "y"],
    );
    assert!(
        e.contains("bad.csv, line 3, column `x`: `two` is not a number"),
        "{e}"
    );
    let e = fails(
        dir.path(),
        &["stats", "spearman", "bad.csv", "--x", "z", "--y", "y"],
    );
    assert!(
        e.contains("no column `z`; the columns are: id, x, y"),
        "{e}"
    );
    std::fs::write(
        dir.path().join("const.csv"),
        "x,c,y\n1,5,0\n2,5,1\n3,5,0\n4,5,1\n5,5,1\n",
    )
    .unwrap();
    let e = fails(
        dir.path(),
        &["stats", "logit", "const.csv", "--x", "x,c", "--y", "y"],
    );
    assert!(e.contains("`c`") && e.contains("constant"), "{e}");
    // Spearman's errors name the user's columns as the header writes them, never the
    // library's `x` and `y` (a constant column, with and without the permutation test).
    std::fs::write(
        dir.path().join("age.csv"),
        "Age,DHI total\n40,10\n40,22\n40,31\n40,48\n",
    )
    .unwrap();
    for extra in [&[][..], &["--permutations", "100"][..]] {
        let mut args = vec![
            "stats",
            "spearman",
            "age.csv",
            "--x",
            "age",
            "--y",
            "DHI total",
        ];
        args.extend_from_slice(extra);
        let e = fails(dir.path(), &args);
        assert!(e.contains("variable `Age` is constant"), "{e}");
        assert!(!e.contains("`x`") && !e.contains("`y`"), "{e}");
    }
    std::fs::write(
        dir.path().join("sep.csv"),
        "x,y\n1,0\n2,0\n3,0\n4,1\n5,1\n6,1\n",
    )
    .unwrap();
    let e = fails(
        dir.path(),
        &["stats", "logit", "sep.csv", "--x", "x", "--y", "y"],
    );
    assert!(e.to_lowercase().contains("not estimable"), "{e}");
    assert!(e.contains("separation"), "{e}");
}

#[test]
fn synth_cohort_reproduces_the_bundled_study() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &[
            "synth",
            "cohort",
            "--n",
            "52",
            "--seed",
            "1",
            "--gzip",
            "--out-dir",
            "study",
        ],
    );
    let bundled = recording("study");
    let mut names: Vec<PathBuf> = ["dhi.csv", "info.csv", "truth.csv"]
        .iter()
        .map(PathBuf::from)
        .collect();
    for e in std::fs::read_dir(bundled.join("epochs")).unwrap() {
        names.push(Path::new("epochs").join(e.unwrap().file_name()));
    }
    assert_eq!(names.len(), 3 + 52);
    for n in &names {
        let a = std::fs::read(bundled.join(n)).unwrap();
        let b = std::fs::read(dir.path().join("study").join(n)).unwrap();
        assert!(
            a == b,
            "{} differs from a fresh `vestib synth cohort`",
            n.display()
        );
    }
}

#[test]
fn whole_chain_recovers_the_truth_and_finds_the_built_in_effect() {
    let dir = tempfile::tempdir().unwrap();
    let study = recording("study");
    let mut files: Vec<String> = std::fs::read_dir(study.join("epochs"))
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .collect();
    files.sort();
    let mut args = vec!["epochs"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--out-dir", "pa"]);
    ok(dir.path(), &args);
    let dhi = study.join("dhi.csv").display().to_string();
    let info = study.join("info.csv").display().to_string();
    let out = ok(dir.path(), &["dhi", &dhi, "--out", "scores.csv"]);
    assert!(out.contains("light"), "{out}");
    ok(
        dir.path(),
        &[
            "study",
            "--pa",
            "pa/participants.csv",
            "--dhi",
            &dhi,
            "--participants",
            &info,
            "--out-dir",
            "report",
        ],
    );

    // PA recovered exactly: the generator's truth against what `vestib epochs` read
    // back from the ActiLife CSV files.
    let truth = Table::read(&study.join("truth.csv")).unwrap();
    let pa = Table::read(&dir.path().join("pa/participants.csv")).unwrap();
    for col in [
        "sedentary_min_per_day",
        "light_min_per_day",
        "moderate_min_per_day",
        "vigorous_min_per_day",
    ] {
        let (a, b) = (truth.numeric(col).unwrap(), pa.numeric(col).unwrap());
        for (x, y) in a.iter().zip(&b) {
            close(*y, *x, 1e-12, col);
        }
    }
    // DHI totals: the generator's against `vestib dhi`'s.
    let scores = Table::read(&dir.path().join("scores.csv")).unwrap();
    let ids = scores.text("id").unwrap();
    let totals = scores.numeric("total").unwrap();
    let truth_ids = truth.text("id").unwrap();
    let truth_dhi = truth.numeric("dhi_total").unwrap();
    for (id, t) in ids.iter().zip(&totals) {
        let k = truth_ids.iter().position(|x| x == id).unwrap();
        assert_eq!(*t, truth_dhi[k], "{id}");
    }
    assert_eq!(ids.len(), truth_dhi.iter().filter(|v| !v.is_nan()).count());

    // The report's logistic regression equals the library's on the truth, and finds
    // the built-in effect: an odds ratio above 1 per daily vigorous minute.
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("report/report.json")).unwrap(),
    )
    .unwrap();
    let y: Vec<f64> = truth
        .text("dizziness")
        .unwrap()
        .iter()
        .map(|d| if d == "yes" { 1.0 } else { 0.0 })
        .collect();
    let x: Vec<Vec<f64>> = [
        "sedentary_min_per_day",
        "light_min_per_day",
        "moderate_min_per_day",
        "vigorous_min_per_day",
    ]
    .iter()
    .map(|c| truth.numeric(c).unwrap())
    .collect();
    let names: Vec<String> = ["sedentary", "light", "moderate", "vigorous"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let fit = vestib::study::stats::logit(&y, &x, &names, Default::default()).unwrap();
    let coefs = report["logit"]["coefficients"].as_array().unwrap();
    for (c, want) in coefs.iter().zip(&fit.coefficients) {
        close(c["b"].as_f64().unwrap(), want.b, 1e-9, "report logit b");
        close(c["se"].as_f64().unwrap(), want.se, 1e-9, "report logit se");
    }
    let vig = &coefs[3];
    assert!(vig["odds_ratio"].as_f64().unwrap() > 1.0, "{vig}");
    let sp = report["spearman"].as_array().unwrap();
    assert!(
        sp[3]["r"].as_f64().unwrap() > 0.0,
        "DHI vs vigorous: {}",
        sp[3]
    );
    assert!(
        sp[3]["p"].as_f64().unwrap() < 0.05,
        "DHI vs vigorous: {}",
        sp[3]
    );
    assert!(report["chi2"]["p"].is_number());

    let md = std::fs::read_to_string(dir.path().join("report/report.md")).unwrap();
    for section in [
        "Sample",
        "DHI handicap",
        "DHI subscales",
        "Spearman",
        "Table 1",
        "Hosmer and Lemeshow",
        "Chi-Square Tests",
    ] {
        assert!(md.contains(section), "report.md lacks {section}");
    }
    let png = std::fs::read(dir.path().join("report/dhi_vs_pa.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    for t in [
        "sample",
        "dhi_severity",
        "spearman",
        "logit",
        "hosmer_lemeshow",
        "chi2",
        "analysis",
    ] {
        assert!(
            dir.path().join(format!("report/{t}.csv")).exists(),
            "{t}.csv"
        );
    }
}

#[test]
fn study_lists_mismatched_ids_and_rejects_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    let mut pa = String::from(
        "participant,valid,sedentary_min_per_day,light_min_per_day,moderate_min_per_day,vigorous_min_per_day\n",
    );
    let mut info = String::from("id,dizziness,sport_impact\n");
    let mut dhi = String::from("id");
    for i in 1..=25 {
        dhi.push_str(&format!(",dhi{i}"));
    }
    dhi.push('\n');
    for i in 0..12 {
        let vig = (i % 5) as f64 * 3.0 + (i as f64) * 0.1;
        pa.push_str(&format!(
            "S{i},{},{},{},{},{}\n",
            i != 11,
            500.0 + i as f64,
            300.0 - 7.0 * i as f64,
            20.0 + (i * 7 % 5) as f64,
            vig
        ));
        let dizzy = i % 3 != 0;
        if i != 10 {
            info.push_str(&format!(
                "S{i},{},{}\n",
                if dizzy { "yes" } else { "no" },
                if i % 2 == 0 { "high" } else { "low" }
            ));
        }
        if dizzy {
            dhi.push_str(&format!("S{i}"));
            for k in 0..25 {
                dhi.push_str(&format!(",{}", (i + k) % 3));
            }
            dhi.push('\n');
        }
    }
    dhi.push_str("X99");
    for _ in 0..25 {
        dhi.push_str(",1");
    }
    dhi.push('\n');
    std::fs::write(p.join("pa.csv"), &pa).unwrap();
    std::fs::write(p.join("info.csv"), &info).unwrap();
    std::fs::write(p.join("dhi.csv"), &dhi).unwrap();
    let out = run_vestib(
        p,
        &[
            "study",
            "--pa",
            "pa.csv",
            "--dhi",
            "dhi.csv",
            "--participants",
            "info.csv",
            "--out-dir",
            "r",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("`S11`: PA data not valid"), "{err}");
    assert!(
        err.contains("`S10`: in the PA file but not in the participant file"),
        "{err}"
    );
    assert!(
        err.contains("`X99`: has DHI answers but no PA data"),
        "{err}"
    );
    let md = std::fs::read_to_string(p.join("r/report.md")).unwrap();
    assert!(
        md.contains("X99") && md.contains("S10") && md.contains("S11"),
        "{md}"
    );

    std::fs::write(p.join("info.csv"), format!("{info}S3,no,low\n")).unwrap();
    let e = fails(
        p,
        &[
            "study",
            "--pa",
            "pa.csv",
            "--dhi",
            "dhi.csv",
            "--participants",
            "info.csv",
            "--out-dir",
            "r",
        ],
    );
    assert!(e.contains("participant `S3` appears twice"), "{e}");
}

#[test]
fn dhi_command_scores_and_reports_bad_answers() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    let mut text = String::from("id");
    for i in 1..=25 {
        text.push_str(&format!(",dhi{i}"));
    }
    text.push('\n');
    // A: every item "often" (3): total 75, physical 21, functional 27, emotional 27.
    text.push('A');
    for _ in 0..25 {
        text.push_str(",3");
    }
    text.push('\n');
    // B: item 7 answered 5 (out of range on the 0-4 scale).
    text.push('B');
    for i in 1..=25 {
        text.push_str(if i == 7 { ",5" } else { ",0" });
    }
    text.push('\n');
    std::fs::write(p.join("dhi.csv"), &text).unwrap();
    let out = run_vestib(p, &["dhi", "dhi.csv", "--out", "scores.csv"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("item 7 answer `5` on line 3 is out of range"),
        "{err}"
    );
    let scores = Table::read(&p.join("scores.csv")).unwrap();
    assert_eq!(scores.numeric("total").unwrap()[0], 75.0);
    assert_eq!(scores.numeric("physical").unwrap()[0], 21.0);
    assert_eq!(scores.numeric("functional").unwrap()[0], 27.0);
    assert_eq!(scores.numeric("emotional").unwrap()[0], 27.0);
    assert_eq!(scores.text("severity").unwrap()[0], "severe");
    assert!(
        scores.numeric("total").unwrap()[1].is_nan(),
        "B is missing, not 0"
    );

    std::fs::write(p.join("dup.csv"), format!("{text}A{}\n", ",1".repeat(25))).unwrap();
    let e = fails(p, &["dhi", "dup.csv"]);
    assert!(
        e.contains("dup.csv, line 4: participant `A` appears twice: on line 2 and on line 4"),
        "{e}"
    );
    let e = fails(p, &["dhi", "dhi.csv", "--scale", "likert"]);
    assert!(e.contains("original") && e.contains("pt5"), "{e}");
    let e = fails(p, &["dhi", "dhi.csv", "--bands", "low:0-10,high:12-100"]);
    assert!(e.contains("11"), "{e}");
}

/// `stats describe` without `--x` describes every numeric column (as SPSS's
/// Descriptives on all scale variables); the other tests still need `--x`.
#[test]
fn stats_describe_without_columns_takes_every_numeric_one() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("d.csv");
    std::fs::write(
        &f,
        "id,age,group,bmi\nP1,30,a,22.5\nP2,40,b,NA\nP3,50,a,27.5\n",
    )
    .unwrap();
    let fs = f.to_str().unwrap();
    let out = ok(dir.path(), &["stats", "describe", fs, "--json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    let vars = v["variables"].as_array().unwrap();
    let names: Vec<&str> = vars.iter().filter_map(|c| c["name"].as_str()).collect();
    assert_eq!(names, ["age", "bmi"], "{out}");
    assert_eq!(
        vars[0]["descriptives"]["mean"].as_f64(),
        Some(40.0),
        "{out}"
    );
    assert_eq!(vars[1]["descriptives"]["n"].as_u64(), Some(2), "{out}");
    let e = fails(dir.path(), &["stats", "spearman", fs, "--y", "age"]);
    assert!(e.contains("--x"), "{e}");
    let text = dir.path().join("t.csv");
    std::fs::write(&text, "id,group\nP1,a\nP2,b\n").unwrap();
    let e = fails(dir.path(), &["stats", "describe", text.to_str().unwrap()]);
    assert!(e.contains("no column holds numbers"), "{e}");
}

/// `vestib dhi` reports mean and SD (n - 1) of the total and each subscale over the
/// scored participants, equal to those computed here from its own scores.
#[test]
fn dhi_reports_mean_and_sd_per_subscale() {
    let dir = tempfile::tempdir().unwrap();
    let dhi = workspace_root().join("recordings/study/dhi.csv");
    let out = ok(dir.path(), &["dhi", dhi.to_str().unwrap(), "--json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    let scores = v["scores"].as_array().unwrap();
    for (k, name) in ["total", "physical", "functional", "emotional"]
        .iter()
        .enumerate()
    {
        let xs: Vec<f64> = scores.iter().filter_map(|s| s[*name].as_f64()).collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let got = &v["summary"]["subscales"][k];
        assert_eq!(got[0], *name);
        close(got[1]["mean"].as_f64().unwrap(), mean, 1e-12, name);
        close(got[1]["sd"].as_f64().unwrap(), sd, 1e-12, name);
    }
    let text = ok(dir.path(), &["dhi", dhi.to_str().unwrap()]);
    assert!(
        text.contains("Std. Deviation") && text.contains("emotional"),
        "{text}"
    );
}

/// `vestib ... | head`: a reader that closes the pipe early ends vestib quietly (killed
/// by SIGPIPE, as Unix tools are), never with a panic.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    // 3000 numeric columns: about 200 KB of descriptives, more than a pipe holds.
    let n = 3000;
    let header: Vec<String> = (0..n).map(|i| format!("v{i}")).collect();
    let mut text = header.join(",") + "\n";
    for r in 0..5 {
        let row: Vec<String> = (0..n).map(|i| (i * 7 + r).to_string()).collect();
        text += &(row.join(",") + "\n");
    }
    std::fs::write(dir.path().join("wide.csv"), text).unwrap();
    let mut child = std::process::Command::new(crate::util::vestib_bin())
        .args(["stats", "describe", "wide.csv"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 100];
    child.stdout.take().unwrap().read_exact(&mut head).unwrap();
    // The pipe is closed here (stdout dropped).
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        status.success() || status.signal() == Some(13),
        "{status:?}: {err}"
    );
}

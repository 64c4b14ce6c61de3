//! The spelling of `neurosym-train train` before its `sgan` / `darnn` subcommands, rewritten to the
//! current one so that old command lines keep working:
//! `train --arch neurosym-darnn --darnn-hidden 12 …` becomes
//! `train darnn --arch neurosym-darnn --hidden 12 …`, and `train --arch sgan …` (or no `--arch`,
//! whose default was neurosym-sgan) becomes `train sgan --arch sgan …`.

use std::ffi::OsString;

/// The arguments with an old-style `train` command line rewritten, and whether it was one.
pub fn upgrade(argv: Vec<OsString>) -> (Vec<OsString>, bool) {
    let is_legacy = argv.get(1).is_some_and(|a| a == "train")
        && argv
            .get(2)
            .and_then(|a| a.to_str())
            .is_some_and(|a| a.starts_with("--") && a != "--help");
    if !is_legacy {
        return (argv, false);
    }
    let darnn = matches!(arch(&argv).as_deref(), Some("darnn" | "neurosym-darnn"));
    let mut out: Vec<OsString> = Vec::with_capacity(argv.len() + 1);
    out.extend(argv[..2].iter().cloned());
    out.push(if darnn { "darnn" } else { "sgan" }.into());
    for a in &argv[2..] {
        match a.to_str().and_then(|s| s.strip_prefix("--darnn-")) {
            Some(rest) if darnn => out.push(format!("--{rest}").into()),
            _ => out.push(a.clone()),
        }
    }
    (out, true)
}

/// The value of `--arch` (`--arch X` or `--arch=X`), if given.
fn arch(argv: &[OsString]) -> Option<String> {
    let strs: Vec<&str> = argv.iter().filter_map(|a| a.to_str()).collect();
    strs.iter().enumerate().find_map(|(i, a)| {
        if *a == "--arch" {
            strs.get(i + 1).map(|v| v.to_string())
        } else {
            a.strip_prefix("--arch=").map(str::to_string)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(line: &str) -> Vec<OsString> {
        line.split_whitespace().map(OsString::from).collect()
    }

    #[test]
    fn old_darnn_line_becomes_the_darnn_subcommand() {
        let (got, changed) = upgrade(args(
            "nt train --arch neurosym-darnn --dataset jrdb-cafe --darnn-hidden 12 --darnn-no-input-attention",
        ));
        assert!(changed);
        assert_eq!(
            got,
            args(
                "nt train darnn --arch neurosym-darnn --dataset jrdb-cafe --hidden 12 --no-input-attention"
            )
        );
    }

    #[test]
    fn old_sgan_lines_become_the_sgan_subcommand() {
        let (got, changed) = upgrade(args("nt train --dataset zara1 --arch=sgan --out m"));
        assert!(changed);
        assert_eq!(
            got,
            args("nt train sgan --dataset zara1 --arch=sgan --out m")
        );
        // No --arch: the old default, neurosym-sgan, is an SGAN-family model.
        let (got, _) = upgrade(args("nt train --dataset zara1 --out m"));
        assert_eq!(got, args("nt train sgan --dataset zara1 --out m"));
    }

    #[test]
    fn current_lines_are_left_alone() {
        for line in [
            "nt train sgan --dataset zara1 --out m",
            "nt train darnn --out m",
            "nt train --help",
            "nt eval --model cv",
            "nt train",
        ] {
            assert_eq!(upgrade(args(line)), (args(line), false), "{line}");
        }
    }
}

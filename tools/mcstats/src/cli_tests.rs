//! Unit tests of the command line: flags to parameters, refused values name their flag.

use super::*;

fn parse(args: &[&str]) -> Result<Params, CliError> {
    let mut v = vec!["mcstats", "runs", "-o", "out"];
    v.extend_from_slice(args);
    Cli::try_parse_from(v)
        .map_err(|e| CliError::Input(e.to_string()))?
        .params()
}

#[test]
fn defaults() {
    let p = parse(&[]).unwrap();
    assert_eq!(p, Params::default());
}

#[test]
fn options_parse_and_validate() {
    let p = parse(&[
        "--group-by",
        "geometry,scheme",
        "--reference",
        "none",
        "--subsample",
        "--subsets",
        "50",
        "--formats",
        "svg",
        "--seed",
        "9",
    ])
    .unwrap();
    assert_eq!(
        p.group.group_by,
        Some(vec!["geometry".to_string(), "scheme".to_string()])
    );
    assert_eq!(p.group.reference, None);
    let s = p.subsample.unwrap();
    assert_eq!((s.max_subsets, s.seed), (50, 9));
    assert_eq!(p.formats, vec![Format::Svg]);
    let p = parse(&["--reference", "scheme=ref", "--match", "geometry,size"]).unwrap();
    assert_eq!(p.group.reference, Some(("scheme".into(), "ref".into())));
    assert_eq!(
        p.group.match_keys,
        vec!["geometry".to_string(), "size".to_string()]
    );
    for bad in [
        vec!["--reference", "irpp"],
        vec!["--formats", "jpg"],
        vec!["--confidence", "1.5"],
        vec!["--fractile", "-0.1"],
        vec!["--subsets", "0"],
        vec!["--grid", "1"],
        vec!["--group-by", "geometry=cube"],
    ] {
        let e = parse(&bad)
            .err()
            .unwrap_or_else(|| panic!("{bad:?} accepted"));
        assert_eq!(e.code(), 2);
        assert!(e.to_string().contains(bad[0]), "{e}");
    }
}

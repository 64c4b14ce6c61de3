//! Key expressions: exact strings, builders and parsers.

use neurosym_proto::keys;

#[test]
fn keys_are_the_documented_strings() {
    assert_eq!(keys::PREFIX, "neurosym/v1");
    assert_eq!(
        keys::predict("neurosym-sgan"),
        "neurosym/v1/predict/neurosym-sgan"
    );
    assert_eq!(
        keys::predict(keys::DEFAULT_MODEL),
        "neurosym/v1/predict/default"
    );
    assert_eq!(keys::PREDICT_ANY, "neurosym/v1/predict/*");
    assert_eq!(
        keys::replica_predict("a1b2", "cv"),
        "neurosym/v1/replica/a1b2/predict/cv"
    );
    assert_eq!(
        keys::replica_predict_any("a1b2"),
        "neurosym/v1/replica/a1b2/predict/*"
    );
    assert_eq!(keys::MODELS, "neurosym/v1/models");
    assert_eq!(keys::HEALTH, "neurosym/v1/health");
    assert_eq!(keys::stats("a1b2"), "neurosym/v1/stats/a1b2");
    assert_eq!(keys::STATS_ANY, "neurosym/v1/stats/*");
    assert_eq!(keys::alive("a1b2"), "neurosym/v1/alive/a1b2");
    assert_eq!(keys::ALIVE_ANY, "neurosym/v1/alive/*");
}

#[test]
fn model_is_parsed_from_shared_and_replica_keys() {
    assert_eq!(
        keys::model_from_predict_key(&keys::predict("cv")),
        Some("cv")
    );
    assert_eq!(
        keys::model_from_predict_key(&keys::replica_predict("a1b2", "neurosym-sgan.v2")),
        Some("neurosym-sgan.v2")
    );
    assert_eq!(
        keys::zid_from_replica_key(&keys::replica_predict("a1b2", "cv")),
        Some("a1b2")
    );
    for bad in [
        "neurosym/v1/predict/",
        "neurosym/v1/predict/*",
        "neurosym/v1/predict/**",
        "neurosym/v1/predict/a/b",
        "neurosym/v1/predict/$*",
        "neurosym/v2/predict/cv",
        "neurosym/v1/models",
        "neurosym/v1/replica/a1b2/predict/",
        "neurosym/v1/replica/*/predict/cv",
        "neurosym/v1/replica/a1b2/cv",
        "neurosym/v1/replica//predict/cv",
        "xneurosym/v1/predict/cv",
        "",
    ] {
        assert_eq!(keys::model_from_predict_key(bad), None, "{bad}");
    }
    assert_eq!(keys::zid_from_replica_key(&keys::predict("cv")), None);
}

#[test]
fn zid_is_parsed_from_alive_and_stats_keys() {
    assert_eq!(keys::zid_from_alive_key(&keys::alive("a1b2")), Some("a1b2"));
    assert_eq!(keys::zid_from_stats_key(&keys::stats("a1b2")), Some("a1b2"));
    for bad in [
        keys::ALIVE_ANY,
        "neurosym/v1/alive/",
        "neurosym/v1/alive/a/b",
        "a1b2",
    ] {
        assert_eq!(keys::zid_from_alive_key(bad), None, "{bad}");
    }
    assert_eq!(keys::zid_from_stats_key(keys::STATS_ANY), None);
}

#[test]
fn model_names_are_validated() {
    for good in ["default", "cv", "neurosym-sgan", "da_rnn.v2", "Model 1"] {
        assert!(keys::valid_model_name(good), "{good}");
    }
    for bad in ["", "a/b", "*", "**", "a*", "$*", "a?b", "a#b", "/"] {
        assert!(!keys::valid_model_name(bad), "{bad}");
    }
}

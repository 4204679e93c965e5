//! The longest live run accepted, and the shortest.

use dyndiag_live::live::{MAX_PERIODS, check_periods};

#[test]
fn periods_are_between_one_and_the_limit() {
    assert!(check_periods(1).is_ok());
    assert!(check_periods(MAX_PERIODS).is_ok());
    assert_eq!(check_periods(0).unwrap_err(), "at least one period");
    for p in [MAX_PERIODS + 1, u64::MAX] {
        let e = check_periods(p).unwrap_err();
        assert!(e.contains("more than the limit of 100000000 periods"), "{e}");
    }
}

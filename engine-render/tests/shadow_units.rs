//! The 16 shadow units, property-tested against what the issue asks (and the source lacked):
//! never more than 16; a point light gets its 6 or nothing; unchanged inputs never change the
//! assignment; inputs in any order give the same assignment; small frame-to-frame wobbles of
//! importance change nothing (hysteresis); a newly dominant light gets units the frame it
//! appears.

use engine_render::lighting::shadow_units::{
    Assignment, ShadowUnits, UnitRequest, KEEP_FACTOR, SHADOW_UNITS,
};
use proptest::prelude::*;

fn requests() -> impl Strategy<Value = Vec<UnitRequest>> {
    prop::collection::vec((0u64..40, prop::bool::ANY, 0.01f32..100.0), 0..14).prop_map(|v| {
        let mut seen = std::collections::HashSet::new();
        v.into_iter()
            .filter(|(k, _, _)| seen.insert(*k))
            .map(|(light, point, importance)| UnitRequest {
                light,
                units: if point { 6 } else { 1 },
                importance,
            })
            .collect()
    })
}

/// The rules every assignment obeys, checked from the requests alone.
fn check(requests: &[UnitRequest], a: &Assignment) {
    assert!(a.used as usize <= SHADOW_UNITS);
    let mut all: Vec<u8> = a.units.values().flatten().copied().collect();
    all.sort();
    let n = all.len();
    all.dedup();
    assert_eq!(all.len(), n, "a unit given twice: {a:?}");
    assert!(all.iter().all(|&u| (u as usize) < SHADOW_UNITS));
    assert_eq!(n as u32, a.used);
    for (light, units) in &a.units {
        let r = requests.iter().find(|r| r.light == *light).expect("asked");
        assert_eq!(units.len() as u32, r.units, "all or nothing");
    }
    assert_eq!(a.asked, requests.iter().map(|r| r.units).sum::<u32>());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn assignments_obey_the_rules_and_stay_put(r in requests()) {
        let mut a = ShadowUnits::new();
        let first = a.assign(&r);
        check(&r, &first);
        // The greedy choice fills what it can: a light left out does not fit what is left.
        let left = SHADOW_UNITS as u32 - first.used;
        for q in r.iter().filter(|q| !first.units.contains_key(&q.light)) {
            prop_assert!(q.units > left, "{q:?} would fit in {left}");
        }
        for _ in 0..3 {
            prop_assert_eq!(&a.assign(&r), &first);
        }
    }

    #[test]
    fn the_order_of_requests_does_not_matter(r in requests(), seed in 0u64..1000) {
        let mut shuffled = r.clone();
        // A deterministic shuffle from the seed.
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        for i in (1..shuffled.len()).rev() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            shuffled.swap(i, (s >> 33) as usize % (i + 1));
        }
        let (mut a, mut b) = (ShadowUnits::new(), ShadowUnits::new());
        prop_assert_eq!(a.assign(&r), b.assign(&shuffled));
        // And from a state that holds units.
        prop_assert_eq!(a.assign(&shuffled), b.assign(&r));
    }

    #[test]
    fn small_wobbles_change_nothing(
        r in requests(),
        wobble in prop::collection::vec(prop::collection::vec(1.0f32 / 1.2..1.2, 14), 1..8),
    ) {
        // Each frame every importance is its first frame's times a factor in [1/1.2, 1.2]: no
        // two lights' ratio moves by KEEP_FACTOR or more, so no light should take another's
        // units.
        const { assert!(1.2 * 1.2 < KEEP_FACTOR) };
        let mut a = ShadowUnits::new();
        let first = a.assign(&r);
        for w in wobble {
            let frame: Vec<UnitRequest> = r
                .iter()
                .zip(&w)
                .map(|(q, f)| UnitRequest { importance: q.importance * f, ..*q })
                .collect();
            let got = a.assign(&frame);
            check(&frame, &got);
            prop_assert_eq!(&got.units, &first.units);
        }
    }

    #[test]
    fn a_newly_dominant_light_takes_units_at_once(r in requests(), point in prop::bool::ANY) {
        let mut a = ShadowUnits::new();
        a.assign(&r);
        let top = r.iter().map(|q| q.importance).fold(0.0f32, f32::max);
        let newcomer = UnitRequest {
            light: 1000,
            units: if point { 6 } else { 1 },
            importance: top * KEEP_FACTOR * 1.01 + 1.0,
        };
        let mut next = r.clone();
        next.push(newcomer);
        let got = a.assign(&next);
        check(&next, &got);
        prop_assert!(got.units.contains_key(&1000));
    }
}

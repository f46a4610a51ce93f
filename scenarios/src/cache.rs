//! The process-wide cache of random road profiles: a profile (the height and slope grids of
//! both tracks, the pruned inverse DFTs of `agrivib_model::road` to build) depends only on its
//! [`RoadProfileKey`] (grade, seed and band; not the speed, the grids are in road
//! coordinates), so every run with the key after the first reads the same grids. Bounded:
//! at most [`ROAD_CACHE_PROFILES`] profiles of 16 MiB each (64 MiB), the least recently used
//! dropped first; a run that holds a dropped profile keeps it alive until it ends.

use agrivib_model::road::{RandomRoad, RoadProfileKey};
use std::sync::{Arc, Mutex};

/// Profiles the cache keeps at most. Each holds `2 tracks × 524 288 points × [height, slope]`
/// f64, 16 MiB, so the cache holds at most 64 MiB.
pub const ROAD_CACHE_PROFILES: usize = 4;

/// The profiles, most recently used last.
static PROFILES: Mutex<Vec<(RoadProfileKey, Arc<RandomRoad>)>> = Mutex::new(Vec::new());

/// The profile of `key`: the cached one, or one built now (outside the lock, so that other
/// runs are not held up by it) and cached. Bit for bit the profile `key.build()` gives.
pub(crate) fn road_profile(key: &RoadProfileKey) -> Arc<RandomRoad> {
    if let Some(found) = lookup(key) {
        return found;
    }
    let built = Arc::new(key.build());
    let mut profiles = lock();
    // Another run may have built it meanwhile: keep one.
    if let Some(found) = take(&mut profiles, key) {
        profiles.push((*key, found.clone()));
        return found;
    }
    if profiles.len() >= ROAD_CACHE_PROFILES {
        profiles.remove(0);
    }
    profiles.push((*key, built.clone()));
    built
}

fn lock() -> std::sync::MutexGuard<'static, Vec<(RoadProfileKey, Arc<RandomRoad>)>> {
    // A panic while the lock was held cannot leave the list half changed (each change is one
    // push or remove), so a poisoned lock is still a good list.
    PROFILES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes the profile of `key` from the list, if there.
fn take(
    profiles: &mut Vec<(RoadProfileKey, Arc<RandomRoad>)>,
    key: &RoadProfileKey,
) -> Option<Arc<RandomRoad>> {
    let at = profiles.iter().position(|(k, _)| k == key)?;
    Some(profiles.remove(at).1)
}

/// The cached profile of `key`, marked most recently used.
fn lookup(key: &RoadProfileKey) -> Option<Arc<RandomRoad>> {
    let mut profiles = lock();
    let found = take(&mut profiles, key)?;
    profiles.push((*key, found.clone()));
    Some(found)
}

/// Whether the profile of `key` is cached now (for tests).
#[cfg(test)]
pub(crate) fn is_cached(key: &RoadProfileKey) -> bool {
    lock().iter().any(|(k, _)| k == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(seed: u64) -> RoadProfileKey {
        RoadProfileKey {
            grade_code: 2.0,
            seed: 1000 + seed,
            n_min: 0.011,
            n_max: 2.83,
            contact_length: 0.0,
        }
    }

    #[test]
    fn a_cached_profile_is_the_built_one_and_is_shared() {
        let k = key(0);
        let first = road_profile(&k);
        let again = road_profile(&k);
        assert!(Arc::ptr_eq(&first, &again), "the second call built afresh");
        let fresh = k.build();
        assert_eq!(first.left.grid_heights(), fresh.left.grid_heights());
        assert_eq!(first.left.grid_slopes(), fresh.left.grid_slopes());
        assert_eq!(first.right.grid_heights(), fresh.right.grid_heights());
        assert_eq!(first.right.grid_slopes(), fresh.right.grid_slopes());
    }

    #[test]
    fn a_run_on_a_cached_profile_is_bit_identical_to_one_on_a_fresh_profile() {
        use agrivib_model::{output_index, simulation, Model, Parameters};
        let p = Parameters {
            road_grade: 4.0,
            road_seed: 77.0,
            engine_excitation: 1.0,
            motor_excitation: 1.0,
            ..Default::default()
        };
        let k = RoadProfileKey::of(&p).unwrap();
        road_profile(&k);
        assert!(is_cached(&k));
        let channels = [output_index("a_cab").unwrap(), output_index("z_a").unwrap()];
        let history = |model: Model| {
            simulation::run(Arc::new(model), 2.0, 512.0, &channels, |_| true)
                .unwrap()
                .unwrap()
                .values
        };
        let cached = history(Model::with_road_profile(&p, road_profile).unwrap());
        let fresh = history(Model::new(&p).unwrap());
        assert_eq!(cached, fresh);
    }

    #[test]
    fn the_engine_gives_the_same_result_from_the_cache() {
        let request = serde_json::json!({"preset": "paper-random-road-d-30kmh", "overrides": {
            "duration_s": 12, "settle_s": 1, "seed": 4242, "time_series": {"rate_hz": 256}}});
        let scenario = crate::ScenarioRequest::scenario_from(&request).unwrap();
        let key = RoadProfileKey::of(&scenario.model_parameters()).unwrap();
        let without_timings = |r: crate::ScenarioResult| match r {
            crate::ScenarioResult::Run(r) => (r.channels, r.time_series),
            _ => unreachable!("a random_road run"),
        };
        let first = without_timings(crate::run(&scenario, &mut |_| true).unwrap());
        assert!(is_cached(&key));
        let second = without_timings(crate::run(&scenario, &mut |_| true).unwrap());
        assert_eq!(first, second);
    }

    #[test]
    fn the_cache_is_bounded_and_drops_the_least_recently_used() {
        // Other tests use the cache at the same time, so only this test's keys are looked at:
        // after ROAD_CACHE_PROFILES newer ones, the oldest of them is gone.
        let keys: Vec<_> = (1..=ROAD_CACHE_PROFILES as u64 + 1).map(key).collect();
        for k in &keys {
            road_profile(k);
        }
        assert!(lock().len() <= ROAD_CACHE_PROFILES);
        assert!(is_cached(keys.last().unwrap()));
        assert!(!is_cached(&keys[0]));
    }
}

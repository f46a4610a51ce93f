//! The documents the service answers with, as types: their JSON Schemas in the OpenAPI
//! document are derived from the same types that serialise them.

use crate::queue::QueueSnapshot;
use crate::store::space::StoreUsage;
use crate::store::{JobRecord, Status};
use agrivib_model::parameters::ParameterInfo;
use agrivib_model::response::Mode;
use agrivib_model::state_space::OutputInfo;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A link (OGC API – Processes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Link {
    pub href: String,
    pub rel: String,
    /// The media type of what it points to.
    #[serde(rename = "type")]
    pub media_type: String,
    pub title: String,
}

impl Link {
    pub fn new(href: String, rel: &str, media_type: &str, title: &str) -> Link {
        Link {
            href,
            rel: rel.into(),
            media_type: media_type.into(),
            title: title.into(),
        }
    }
}

/// The status of a job (OGC API – Processes `statusInfo`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StatusInfo {
    #[serde(rename = "jobID")]
    pub job_id: String,
    pub status: Status,
    /// Always `process`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Always `scenario`.
    #[serde(rename = "processID")]
    pub process_id: String,
    /// What happened last (a failure's reason).
    pub message: String,
    /// RFC 3339 UTC.
    pub created: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub started: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finished: Option<String>,
    pub updated: String,
    /// 0–100
    pub progress: u8,
    /// The batch the job belongs to.
    #[serde(rename = "batchID", default, skip_serializing_if = "Option::is_none")]
    pub batch_id: Option<String>,
    /// What its batch set in this job: field path → value, and `variant` (the scenario's
    /// `swept`); absent when nothing was.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub swept: BTreeMap<String, serde_json::Value>,
    /// `self`; `results` once successful; `collection` (the batch's summary) in a batch.
    pub links: Vec<Link>,
}

/// A page of `GET /v1/jobs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct JobList {
    pub jobs: Vec<StatusInfo>,
    /// Jobs that match the filter, on all pages.
    pub number_matched: u64,
    pub number_returned: u64,
    /// `self`, and `next` / `prev` where there are such pages.
    pub links: Vec<Link>,
}

/// The answer to `POST /v1/batches`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BatchAccepted {
    #[serde(rename = "batchID")]
    pub batch_id: String,
    #[serde(rename = "numberOfJobs")]
    pub number_of_jobs: usize,
    /// In the order of the batch's scenarios (or sweep values).
    pub jobs: Vec<StatusInfo>,
    /// `monitor`: the batch's jobs.
    pub links: Vec<Link>,
}

/// One preset of `GET /v1/scenarios`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PresetEntry {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub links: Vec<Link>,
}

/// `GET /v1/scenarios`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PresetList {
    pub scenarios: Vec<PresetEntry>,
}

/// Whether the service can take work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum HealthStatus {
    /// Up, and the store takes writes (`200`).
    Ok,
    /// Up, but the store cannot take new work: the disk refused a write or has no room, or the
    /// quota is used up (`503`, with `reason`).
    Degraded,
}

/// Whether the service is up and can take work, its queue's counts and its store's sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Health {
    pub status: HealthStatus,
    /// Why it is degraded (what failed and what to do).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub queue: QueueSnapshot,
    /// Null when the store cannot be read.
    pub store: Option<StoreUsage>,
}

/// The model: every parameter (unit, default, rule), every output, and the modes at the
/// default parameters.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ModelDocument {
    pub parameters: Vec<ParameterInfo>,
    pub outputs: Vec<OutputInfo>,
    /// Undamped, ascending, Hz.
    pub natural_frequencies_hz: Vec<f64>,
    pub damped_modes: Vec<Mode>,
    /// Static tyre loads `F_static_1..6` at the default parameters (`gravity` 9.81 m/s²), N,
    /// positive in compression, wheels 1 … 6: what each tyre carries at rest on a level road
    /// (a total load `F_tyre_total_i` below zero is lift-off).
    pub static_tyre_loads_n: Vec<f64>,
}

pub fn job_path(id: &str) -> String {
    format!("/v1/jobs/{id}")
}

/// The status document of a job, with the values its batch set in it.
pub fn labelled_status_info(
    job: &JobRecord,
    swept: BTreeMap<String, serde_json::Value>,
) -> StatusInfo {
    let mut info = status_info(job);
    info.swept = swept;
    info
}

/// The status document of a job (without its `swept` labels, which are in its scenario:
/// [`labelled_status_info`]).
pub fn status_info(job: &JobRecord) -> StatusInfo {
    let path = job_path(&job.id);
    let mut links = vec![Link::new(
        path.clone(),
        "self",
        "application/json",
        "this document",
    )];
    if job.status == Status::Successful {
        links.push(Link::new(
            format!("{path}/results"),
            "http://www.opengis.net/def/rel/ogc/1.0/results",
            "application/json",
            "results",
        ));
    }
    if let Some(batch) = &job.batch_id {
        links.push(super::batches::summary_link(batch));
    }
    StatusInfo {
        job_id: job.id.clone(),
        status: job.status,
        kind: "process".into(),
        process_id: job.process_id.clone(),
        message: job.message.clone(),
        created: rfc3339(job.created_ms),
        started: job.started_ms.map(rfc3339),
        finished: job.finished_ms.map(rfc3339),
        updated: rfc3339(job.updated_ms),
        progress: job.progress,
        batch_id: job.batch_id.clone(),
        swept: BTreeMap::new(),
        links,
    }
}

/// An RFC 3339 UTC timestamp of the store's milliseconds.
pub fn rfc3339(ms: i64) -> String {
    let seconds = ms.div_euclid(1000);
    let millis = ms.rem_euclid(1000);
    let days = seconds.div_euclid(86_400);
    let second_of_day = seconds.rem_euclid(86_400);
    // Days to the civil date (H. Hinnant's algorithm, proleptic Gregorian).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_index = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_index + 2) / 5 + 1;
    let month = if month_index < 10 {
        month_index + 3
    } else {
        month_index - 9
    };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{millis:03}Z",
        second_of_day / 3600,
        second_of_day % 3600 / 60,
        second_of_day % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_rfc3339_utc() {
        assert_eq!(rfc3339(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(rfc3339(951_782_400_123), "2000-02-29T00:00:00.123Z");
        assert_eq!(rfc3339(1_767_225_599_999), "2025-12-31T23:59:59.999Z");
    }
}

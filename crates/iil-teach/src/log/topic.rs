//! The channels of a run's log and their JSON schemas.

/// One channel of the log. Every channel has a JSON schema and carries JSON messages.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// Every step of every phase: [`Transition`](crate::records::Transition).
    Transition,
    /// Every raw feedback event: [`FeedbackEvent`](crate::records::FeedbackEvent).
    Feedback,
    /// Episode summaries: [`EpisodeSummary`](crate::records::EpisodeSummary).
    Episode,
    /// Evaluation summaries: [`EvaluationSummary`](crate::records::EvaluationSummary).
    Evaluation,
    /// Image observations as `foxglove.RawImage` ([`RawImage`](super::RawImage)).
    Camera,
}

impl Topic {
    /// Every topic, in channel-id order.
    pub const ALL: [Topic; 5] = [
        Topic::Transition,
        Topic::Feedback,
        Topic::Episode,
        Topic::Evaluation,
        Topic::Camera,
    ];

    /// The channel's topic name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Transition => "/iil/transition",
            Topic::Feedback => "/iil/feedback",
            Topic::Episode => "/iil/episode",
            Topic::Evaluation => "/iil/evaluation",
            Topic::Camera => "/iil/camera",
        }
    }

    /// The topic named `name`, if it is one of ours.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The schema's name (its `"title"`).
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Transition => "iil.Transition",
            Topic::Feedback => "iil.FeedbackEvent",
            Topic::Episode => "iil.EpisodeSummary",
            Topic::Evaluation => "iil.EvaluationSummary",
            Topic::Camera => "foxglove.RawImage",
        }
    }

    /// The JSON schema (encoding `jsonschema`) of the channel's messages.
    pub fn schema(self) -> &'static str {
        match self {
            Topic::Transition => include_str!("schemas/transition.json"),
            Topic::Feedback => include_str!("schemas/feedback.json"),
            Topic::Episode => include_str!("schemas/episode.json"),
            Topic::Evaluation => include_str!("schemas/evaluation.json"),
            Topic::Camera => include_str!("schemas/raw_image.json"),
        }
    }

    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::keys::KeyInput;

    #[test]
    fn schemas_are_json_objects_titled_by_their_name() {
        for topic in Topic::ALL {
            let schema: serde_json::Value = serde_json::from_str(topic.schema()).unwrap();
            assert_eq!(schema["title"], topic.schema_name(), "{topic:?}");
            assert_eq!(schema["type"], "object");
            assert_eq!(Topic::from_name(topic.name()), Some(topic));
        }
    }

    #[test]
    fn the_feedback_schema_lists_every_key() {
        let schema: serde_json::Value = serde_json::from_str(Topic::Feedback.schema()).unwrap();
        let keys = &schema["properties"]["signal"]["oneOf"][0]["properties"]["key"]["enum"];
        let names: Vec<String> = KeyInput::names().collect();
        assert_eq!(keys, &serde_json::json!(names));
    }
}

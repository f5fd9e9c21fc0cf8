//! The JSON form of a scene's pictures: `{"height", "width", "rgb"}` with the bytes in
//! base64, a third larger than the bytes instead of the four times of a list of numbers.

/// `#[serde(with = "wire::picture")]` for an [`Image`](crate::Image) in a scene.
pub(super) mod picture {
    use base64::Engine as _;
    use base64::engine::general_purpose::STANDARD;
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::Image;

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Encoded {
        height: usize,
        width: usize,
        rgb: String,
    }

    pub fn serialize<S: Serializer>(image: &Image, serializer: S) -> Result<S::Ok, S::Error> {
        Encoded {
            height: image.height,
            width: image.width,
            rgb: STANDARD.encode(&image.rgb),
        }
        .serialize(serializer)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Image, D::Error> {
        let Encoded { height, width, rgb } = Encoded::deserialize(deserializer)?;
        let rgb = STANDARD.decode(rgb).map_err(D::Error::custom)?;
        if rgb.len() != height * width * 3 {
            return Err(D::Error::custom(format!(
                "a picture of {height}×{width} has {} bytes, not 3 per pixel",
                rgb.len()
            )));
        }
        Ok(Image { height, width, rgb })
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::{Geometry, Rgba, Scene, ViewBox};
    use crate::{Image, Options, make};

    #[test]
    fn every_env_scene_survives_json() {
        for id in crate::ids() {
            let mut env = make(id, &Options::new()).unwrap();
            env.reset(Some(3), None).unwrap();
            let scene = env.scene().unwrap();
            let json = serde_json::to_string(&scene).unwrap();
            let back: Scene = serde_json::from_str(&json).unwrap();
            assert_eq!(back, scene, "{id}");
        }
    }

    #[test]
    fn a_picture_is_base64_and_its_size_is_checked() {
        let view = ViewBox {
            x0: 0.0,
            y0: 0.0,
            x1: 1.0,
            y1: 1.0,
        };
        let mut scene = Scene::new(view, Rgba::rgb(0, 0, 0));
        let image = Image {
            height: 1,
            width: 2,
            rgb: vec![1, 2, 3, 4, 5, 6],
        };
        scene.picture(0, [0.0, 0.0], [1.0, 1.0], image);
        let json = serde_json::to_value(&scene).unwrap();
        let picture = &json["shapes"][0]["geometry"];
        assert_eq!(picture["kind"], "picture");
        assert_eq!(picture["image"]["rgb"], "AQIDBAUG");
        let mut wrong = json.clone();
        wrong["shapes"][0]["geometry"]["image"]["width"] = 3.into();
        let e = serde_json::from_value::<Scene>(wrong)
            .unwrap_err()
            .to_string();
        assert!(e.contains("a picture of 1×3 has 6 bytes"), "{e}");
        assert!(matches!(
            serde_json::from_value::<Scene>(json).unwrap().shapes[0].geometry,
            Geometry::Picture { .. }
        ));
    }
}

//! OpenCV's own people model (data/opencv/hog_default_people.yml) loads, round-trips
//! through our writer, and bad files are named with their line.

use crowdtrack_shared::data_paths::data_file;
use detector::model::HogModel;

#[test]
fn opencv_default_people_model_loads_and_round_trips() {
    let m = HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap();
    assert_eq!(
        (m.win_size, m.block_size, m.block_stride, m.cell_size, m.nbins),
        ((64, 128), (16, 16), (8, 8), (8, 8), 9)
    );
    assert_eq!(m.descriptor_len(), 3780);
    assert_eq!(m.svm_detector.len(), 3781);
    assert_eq!(m.svm_detector[0], "0.0535938591".parse::<f32>().unwrap());
    assert_eq!(*m.svm_detector.last().unwrap(), "-6.66579151".parse::<f32>().unwrap());
    assert!(m.gamma_correction && !m.signed_gradient);
    assert_eq!(
        (m.win_sigma, m.effective_win_sigma(), m.l2_hys_threshold),
        (4.0, 4.0, 0.2)
    );
    let text = m.to_yaml("opencv_hog_default_people");
    // OpenCV's own layout (cv2.HOGDescriptor reads this output back identically: checked by
    // hand with opencv-python-headless 4.14).
    assert!(text.starts_with(
        "%YAML:1.0\n---\nopencv_hog_default_people: !!opencv-object-detector-hog\n   winSize: [ 64, 128 ]\n"
    ));
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy.yml");
    std::fs::write(&copy, text).unwrap();
    assert_eq!(HogModel::load(&copy).unwrap(), m);
    // Any object name, as HOGDescriptor.save(path, objname) allows.
    std::fs::write(&copy, m.to_yaml("trained")).unwrap();
    assert_eq!(HogModel::load(&copy).unwrap(), m);
}

#[test]
fn xml_models_load_like_yaml_ones() {
    let m = HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap();
    let weights: Vec<String> = m.svm_detector.iter().map(|v| format!("{v:?}")).collect();
    let xml = format!(
        "<?xml version=\"1.0\"?>\n<opencv_storage>\n<hog type_id=\"opencv-object-detector-hog\">\n  <winSize>\n    64 128</winSize>\n  <blockSize>\n    16 16</blockSize>\n  <blockStride>\n    8 8</blockStride>\n  <cellSize>\n    8 8</cellSize>\n  <nbins>9</nbins>\n  <derivAperture>1</derivAperture>\n  <winSigma>4.</winSigma>\n  <histogramNormType>0</histogramNormType>\n  <L2HysThreshold>2.0000000000000001e-01</L2HysThreshold>\n  <gammaCorrection>1</gammaCorrection>\n  <nlevels>64</nlevels>\n  <signedGradient>0</signedGradient>\n  <SVMDetector>\n    {}</SVMDetector></hog>\n</opencv_storage>\n",
        weights.join(" ")
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.xml");
    std::fs::write(&path, xml).unwrap();
    assert_eq!(HogModel::load(&path).unwrap(), m);
}

#[test]
fn bad_model_files_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(data_file("opencv/hog_default_people.yml").unwrap()).unwrap();
    let check = |text: String, expect: &str| {
        let path = dir.path().join("bad.yml");
        std::fs::write(&path, text).unwrap();
        let e = HogModel::load(&path).unwrap_err().to_string();
        assert!(e.contains(expect), "{e}");
    };
    check(
        good.replace("nbins: 9", "nbins: nine"),
        "bad.yml:8: `nbins`: expected an integer",
    );
    check(
        good.replace("   derivAperture: 1\n", "   derivAperture: 1\n   colour: 3\n"),
        "bad.yml:10: unknown field `colour`",
    );
    check(
        good.replace(", -6.66579151 ]", ""),
        "list `SVMDetector` is never closed",
    );
    check(
        good.replace("-0.147214547, ", ""),
        "SVMDetector has 3780 values, expected 3780 weights + 1 bias",
    );
    check(
        good.replace("winSize: [ 64, 128 ]", "winSize: [ 64 ]"),
        "bad.yml:4: `winSize`: expected two positive integers",
    );
}

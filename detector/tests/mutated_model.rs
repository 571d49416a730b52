//! OpenCV's people model (data/opencv) damaged many ways, as YAML and as the XML
//! OpenCV also writes: every copy loads or is refused with an error naming the file, never a
//! panic (a NaN weight is refused, not accepted to detect nothing).

use crowdtrack_shared::data_paths::data_file;
use crowdtrack_shared::mutate::{cases, survive};
use detector::model::HogModel;

fn check(name: &str, original: &[u8], seed: u64) {
    let dir = tempfile::tempdir().unwrap();
    let s = survive(dir.path(), name, original, cases(300), seed, |p| {
        HogModel::load(p).map(|_| ()).map_err(|e| e.to_string())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "{name}: {} refused with the file named, {} accepted",
        s.refused, s.accepted
    );
}

#[test]
fn damaged_models_are_refused_by_name() {
    let yaml = std::fs::read(data_file("opencv/hog_default_people.yml").unwrap()).unwrap();
    check("people.yml", &yaml, 1);
    // The same model in OpenCV's XML persistence.
    let model = HogModel::load(data_file("opencv/hog_default_people.yml").unwrap()).unwrap();
    let weights: Vec<String> = model.svm_detector.iter().map(|w| format!("{w:e}")).collect();
    let xml = format!(
        "<?xml version=\"1.0\"?>\n<opencv_storage>\n<opencv_ocl_svmdetector>\n<winSize>64 128</winSize>\n\
         <blockSize>16 16</blockSize>\n<blockStride>8 8</blockStride>\n<cellSize>8 8</cellSize>\n\
         <nbins>9</nbins>\n<derivAperture>1</derivAperture>\n<winSigma>4.</winSigma>\n<histogramNormType>0</histogramNormType>\n\
         <L2HysThreshold>2.0000000000000001e-01</L2HysThreshold>\n<gammaCorrection>1</gammaCorrection>\n\
         <nlevels>64</nlevels>\n<signedGradient>0</signedGradient>\n<SVMDetector>\n  {}</SVMDetector>\n</opencv_ocl_svmdetector>\n</opencv_storage>\n",
        weights.join(" ")
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("people.xml"), &xml).unwrap();
    let back = HogModel::load(dir.path().join("people.xml")).unwrap();
    assert_eq!(back.svm_detector.len(), model.svm_detector.len());
    check("people.xml", xml.as_bytes(), 2);
}

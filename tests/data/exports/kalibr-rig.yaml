cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  intrinsics: [812.3456789012, 809.8765432109, 321.123456789, 239.987654321]
  distortion_model: radtan
  distortion_coeffs: [-0.281234, 0.0912345, 0.00123456, -0.000456789]
  resolution: [640, 480]
  rostopic: /left/image_raw
cam1:
  T_cn_cnm1:
  - [0.9928007150594591, -0.004589604239147534, -0.11968991482307384, -0.0952]
  - [0.003391055136948722, 0.9999420701267271, -0.010215534040560081, 0.0013]
  - [0.11972986645981379, 0.009736114399680557, 0.9927587658408822, 0.0071]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  intrinsics: [805.1111111111, 803.2222222222, 318.5, 242.25]
  distortion_model: radtan
  distortion_coeffs: [-0.27, 0.085, -0.0009, 0.0011]
  resolution: [640, 480]
  rostopic: /right/image_raw

%YAML 1.2
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 812.34567890120002, 0., 321.12345678899999, 0.,
       809.87654321089997, 239.98765432100001, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.28123399999999998, 0.091234499999999996, 0.00123456,
       -0.00045678899999999998, 0. ]
board_width: 9
board_height: 6
square_size: 0.029999999999999999
avg_reprojection_error: 0.21340000000000001

// The photometric peer: ViSP's photometric visual servoing (Collewet & Marchand: every pixel's
// intensity a feature, vpFeatureLuminance, a Levenberg-Marquardt law on the interaction matrix
// at the target) on uvs's photometric scene (experiments/photometric.yaml): the same picture on
// the same plane, camera, target and start. Calibrated: it is told the intrinsics and the
// plane's depth. Built and run by benchmarks/peer_photometric.py.
//
//   peer_photometric TEXTURE.pgm HALF_WIDTH HALF_HEIGHT MAX_ITERATIONS
//
// Prints one line: the iteration at which the camera first comes within 1% of the start-target
// distance and 1 degree of the target (-1: never), the iterations made, the final position
// error (m) and orientation error (deg), and the median ms an iteration.

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpMath.h>
#include <visp3/core/vpThetaUVector.h>
#include <visp3/core/vpTime.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/robot/vpImageSimulator.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <visp3/visual_features/vpFeatureLuminance.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

double angle_deg(const vpHomogeneousMatrix &a, const vpHomogeneousMatrix &b) {
  vpThetaUVector tu((a * b.inverse()).getRotationMatrix());
  return vpMath::deg(std::sqrt(tu.sumSquare()));
}

double distance(const vpHomogeneousMatrix &a, const vpHomogeneousMatrix &b) {
  vpTranslationVector d = a.inverse().getTranslationVector() - b.inverse().getTranslationVector();
  return std::sqrt(d.sumSquare());
}

}  // namespace

int main(int argc, const char **argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s TEXTURE.pgm HALF_WIDTH HALF_HEIGHT MAX_ITERATIONS\n", argv[0]);
    return 2;
  }
  vpImage<unsigned char> texture;
  vpImageIo::read(texture, argv[1]);
  const double hw = std::atof(argv[2]), hh = std::atof(argv[3]);
  const int most = std::atoi(argv[4]);

  // the plane's corners in its own frame (top left, top right, bottom right, bottom left)
  vpColVector corners[4];
  const double xs[4] = {-hw, hw, hw, -hw}, ys[4] = {-hh, -hh, hh, hh};
  for (int i = 0; i < 4; i++) {
    corners[i].resize(3);
    corners[i][0] = xs[i];
    corners[i][1] = ys[i];
    corners[i][2] = 0;
  }
  vpImageSimulator scene;
  scene.setInterpolationType(vpImageSimulator::BILINEAR_INTERPOLATION);
  scene.init(texture, corners);
  vpCameraParameters cam(870, 870, 160, 120);
  vpImage<unsigned char> image(240, 320, 0), wanted;

  vpHomogeneousMatrix target;  // the plane 1 m in front of the camera
  target[2][3] = 1.0;
  scene.setCameraPosition(target);
  scene.getImage(image, cam);
  wanted = image;

  vpHomogeneousMatrix cMo;
  cMo.buildFrom(0, 0, 1.2, vpMath::rad(15), vpMath::rad(-5), vpMath::rad(20));
  const double start = distance(cMo, target);
  vpHomogeneousMatrix wMo;
  vpSimulatorCamera robot;
  robot.setSamplingTime(0.04);
  robot.setPosition(wMo * cMo.inverse());
  robot.setRobotState(vpRobot::STATE_VELOCITY_CONTROL);

  const double depth = 1.0;
  vpFeatureLuminance current, goal;
  current.init(image.getHeight(), image.getWidth(), depth);
  current.setCameraParameters(cam);
  goal.init(image.getHeight(), image.getWidth(), depth);
  goal.setCameraParameters(cam);
  goal.buildFrom(wanted);
  vpMatrix L;
  goal.interaction(L);  // at the target, as the example does
  const vpMatrix hessian = L.AtA();
  vpMatrix diagonal(6, 6);
  for (unsigned int i = 0; i < 6; i++) diagonal[i][i] = hessian[i][i];

  double mu = 0.01, gain = 30;
  int reached = -1, iterations = 0;
  std::vector<double> ms;
  for (int k = 1; k <= most; k++) {
    const double t0 = vpTime::measureTimeMs();
    scene.setCameraPosition(cMo);
    scene.getImage(image, cam);
    current.buildFrom(image);
    vpColVector error;
    current.error(goal, error);
    if (k > 90) mu = 0.0001;  // Gauss-Newton after 90 iterations, as the example
    const vpMatrix h = (mu * diagonal + hessian).inverseByLU();
    const vpColVector v = -gain * (h * L.t() * error);
    robot.setVelocity(vpRobot::CAMERA_FRAME, v);
    cMo = robot.getPosition().inverse() * wMo;
    ms.push_back(vpTime::measureTimeMs() - t0);
    iterations = k;
    if (reached < 0 && distance(cMo, target) < 0.01 * start && angle_deg(cMo, target) < 1.0) {
      reached = k;
      break;
    }
  }
  std::sort(ms.begin(), ms.end());
  std::printf("%d %d %.6g %.6g %.4f\n", reached, iterations, distance(cMo, target),
              angle_deg(cMo, target), ms.empty() ? 0.0 : ms[ms.size() / 2]);
  return 0;
}

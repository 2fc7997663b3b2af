#include "scene.hpp"

namespace ale::scenes {

std::vector<std::unique_ptr<Scene>> MakeBeamScenes();  // scene_beams.cpp

std::vector<std::unique_ptr<Scene>> MakeAllScenes() {
  std::vector<std::unique_ptr<Scene>> all = MakeBeamScenes();
  return all;
}

}  // namespace ale::scenes

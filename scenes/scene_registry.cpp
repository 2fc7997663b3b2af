#include "scene.hpp"

namespace ale::scenes {

std::vector<std::unique_ptr<Scene>> MakeBeamScenes();        // scene_beams.cpp
std::vector<std::unique_ptr<Scene>> MakeMovingBeamScenes();  // scene_deploy.cpp
std::vector<std::unique_ptr<Scene>> MakeBridgeScenes();      // scene_bridge.cpp

std::vector<std::unique_ptr<Scene>> MakeAllScenes() {
  std::vector<std::unique_ptr<Scene>> all = MakeBeamScenes();
  for (auto& s : MakeMovingBeamScenes()) all.push_back(std::move(s));
  for (auto& s : MakeBridgeScenes()) all.push_back(std::move(s));
  return all;
}

}  // namespace ale::scenes

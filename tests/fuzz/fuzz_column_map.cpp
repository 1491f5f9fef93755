// libFuzzer target: column maps. LoadColumnMap takes a path, so each input is written to a file
// in this process's scratch folder first; a map that loads is then used to read a fixed log
// whose header has both the canonical names and those of the rig_units.json seed.
#include <cstdint>
#include <fstream>
#include <string>

#include "io/log.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = hydtune::fuzz::ScratchDir();
  static const std::string path = dir + "/columns.json";
  static const std::string log = [] {
    const std::string p = dir + "/log.csv";
    std::ofstream(p, std::ios::binary)
        << "t,x,xv,pc,ps,u,v,xv_dot,time_ms,pos,P_A,cmd_V,spool,P_S,vel,spool_rate\n"
           "0,1.52,0,5.5e6,1.03e7,0,0,0,0,1520,22,0,0,1500,0,0\n"
           "0.001,1.5201,1e-6,5.51e6,1.03e7,2e-6,0.1,0.001,1,1520.1,22.1,4,1,1500,100,1\n";
    return p;
  }();
  hydtune::fuzz::WriteBytes(path, data, size);
  hydtune::fuzz::ExpectOnlyHydtuneErrors([&] {
    const hydtune::ColumnMap map = hydtune::LoadColumnMap(path);
    hydtune::ReadLog(log, map);
  });
  return 0;
}

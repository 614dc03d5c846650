// write_sam_contract.cpp - writes the engine's SAM / SAM 2 I/O contract (aff/sam_contract.h,
// sam_contract_json()) to the file named on the command line: the studio bundle's sam_contract.json, which
// bridge.js reads so that the browser feeds the decoder by role with the names the engine declares.
// Run by the wasm build under node (-sNODERAWFS=1: the real file system); builds natively too (tests).
//
//   write_sam_contract build/wasm/studio/sam_contract.json
#include <cstdio>
#include <string>

#include "aff/sam_contract.h"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: write_sam_contract OUT.json\n");
        return 2;
    }
    const std::string text = aff::sam_contract_json();
    std::FILE* f = std::fopen(argv[1], "wb");
    if (!f) {
        std::fprintf(stderr,
                     "write_sam_contract: cannot create %s: check that its folder exists and is writable\n",
                     argv[1]);
        return 1;
    }
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (std::fclose(f) != 0 || !ok) {
        std::fprintf(stderr, "write_sam_contract: writing %s failed (disk full?)\n", argv[1]);
        std::remove(argv[1]);
        return 1;
    }
    return 0;
}

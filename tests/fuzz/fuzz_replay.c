/**
 * @file fuzz_replay.c
 * @brief Runs a fuzz harness (fuzz_calibrate.c or fuzz_scan.c, whichever it is linked with) on
 *        every file given, without libFuzzer: the corpora and every crash found are regression
 *        inputs of the ordinary test builds (ctest fuzz_corpus and fuzz_scan_corpus, under
 *        ASan/UBSan in the sanitize build).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int main(int argc, char **argv) {
    int ran = 0;
    for (int i = 1; i < argc; i++) {
        FILE *f = fopen(argv[i], "rb");
        if (!f) {
            fprintf(stderr, "fuzz_replay: cannot open %s\n", argv[i]);
            return 1;
        }
        static uint8_t buf[1 << 16];
        const size_t size = fread(buf, 1, sizeof buf, f);
        fclose(f);
        LLVMFuzzerTestOneInput(buf, size);
        ran++;
    }
    printf("fuzz_replay: %d input(s), no crash\n", ran);
    return ran > 0 ? 0 : 1;
}

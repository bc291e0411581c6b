# size target: see toolchains/ and the cortex-m4f preset

/*
 * A stand-in for Windows' bcryptprimitives.dll, for the tests under Wine only.
 *
 * Rust's standard library on Windows takes its random numbers (the seeds of HashMap)
 * from ProcessPrng in bcryptprimitives.dll, which every Windows 10 and later has but
 * Wine 8 does not. This DLL exports that one function, filling the buffer from
 * BCryptGenRandom, which Wine does have. It is put beside the Windows test programs,
 * never into an FMU.
 */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        /* BCryptGenRandom takes a 32-bit length. */
        ULONG chunk = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (BCryptGenRandom(NULL, data, chunk, BCRYPT_USE_SYSTEM_PREFERRED_RNG) != 0) {
            return FALSE;
        }
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}

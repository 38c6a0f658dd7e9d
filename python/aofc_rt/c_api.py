"""The C API's generator: a design's ``NAME.hpp``, ``NAME.h`` and ``NAME.cpp`` as text.

:func:`generate` fills the templates in ``c_api_template/`` (``string.Template``: ``${P}`` the C
prefix, ``${name}`` the namespace and file names, the design's numbers and the lines drawn from the
core's lists); :mod:`aofc_rt.export` writes the files and runs the command line, and
:mod:`aofc_rt.fmu` compiles them into an FMU. Nothing here writes a file or runs a compiler.

- ``NAME.hpp``: ``namespace NAME { using Traits = aofc::Traits<...>; aofc::Params<Traits> params(); }``,
  every number constant data with its exact bits (hexadecimal float literals; for ``float`` the
  double rounded to nearest, as ``static_cast<float>`` rounds it), ring capacities sized to the
  design. For C++: ``aofc::Controller<NAME::Traits> c; c.init(NAME::params());``.
- ``NAME.h``: the C API (C99, usable from C++), caller-owned storage ``NAME_t``, no heap.
- ``NAME.cpp``: its implementation (C++17, ``extern "C"``, nothing thrown across it).

:func:`generate_channels` composes N of them into one C API of N channels at one rate (the Python
side is :class:`aofc_rt.MultiController`): channel i is :func:`generate` of ``designs[i]`` under the
name ``NAME_chI``, and ``NAME.h``/``NAME.c`` (C99, templates ``MULTI.h.in``/``MULTI.c.in``) step
them in channel order, ``NAME_step(ctl, y_com[N], y[N], ybar, u[N])``.

The parameter, checkpoint and telemetry entries come from the core's lists (``aofc_rt.spec``); the
generated code also names them through the core's macros, so a core with a new entry does not
compile against stale generated files.
"""
from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from string import Template

import numpy as np

from . import __version__, spec, telemetry
from .design import Design, _channels
from .validation import validate

__all__ = ["generate", "generate_channels", "design_id", "storage_bytes", "capacities", "check_name", "C_KEYWORDS",
           "SCALARS"]

_TEMPLATES = Path(__file__).resolve().parent / "c_api_template"

# C and C++ keywords (C23, C++20, the alternative tokens and common extensions), and the names the
# generated code itself uses at global scope: a NAME among them does not compile.
C_KEYWORDS = frozenset("""
alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t char16_t char32_t class
compl concept const consteval constexpr constinit const_cast continue co_await co_return co_yield decltype
default delete do double dynamic_cast else enum explicit export extern false float for friend goto if inline
int long mutable namespace new noexcept not not_eq nullptr operator or or_eq private protected public
register reinterpret_cast requires restrict return short signed sizeof static static_assert static_cast
struct switch template this thread_local throw true try typedef typeid typename union unsigned using
virtual void volatile wchar_t while xor xor_eq _Alignas _Alignof _Atomic _Bool _Complex _Generic
_Imaginary _Noreturn _Static_assert _Thread_local _BitInt _Decimal32 _Decimal64 _Decimal128 typeof
typeof_unqual fortran aofc std Eigen NULL main
""".split())

# NAME.cpp's own names at file scope (its anonymous namespace), beside aofc, std and Eigen above.
_GENERATED = frozenset("T Ctl api get".split())

# The C library's functions, macros and objects (C17 and C23, and what glibc and newlib declare
# beside them by default: POSIX, BSD and GNU), which share the global scope with namespace NAME.
_MATH = ("acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 frexp ilogb ldexp log "
         "log10 log1p log2 logb modf scalbn scalbln cbrt fabs hypot pow sqrt erf erfc lgamma tgamma ceil floor "
         "nearbyint rint lrint llrint round lround llround trunc fmod remainder remquo copysign nan nextafter "
         "nexttoward fdim fmax fmin fma gamma j0 j1 jn y0 y1 yn drem finite significand scalb exp10 pow10 sincos "
         "cacos casin catan ccos csin ctan cacosh casinh catanh ccosh csinh ctanh cexp clog cabs cpow csqrt carg "
         "cimag conj cproj creal").split()
_C_LIBRARY = frozenset([f + s for f in _MATH for s in ("", "f", "l")] + """
assert NDEBUG complex imaginary I CMPLX CMPLXF CMPLXL isalnum isalpha isblank iscntrl isdigit isgraph islower
isprint ispunct isspace isupper isxdigit tolower toupper isascii toascii errno EDOM EILSEQ ERANGE feclearexcept
fegetexceptflag feraiseexcept fesetexceptflag fetestexcept fegetround fesetround fegetenv feholdexcept fesetenv
feupdateenv CHAR_BIT SCHAR_MIN SCHAR_MAX UCHAR_MAX CHAR_MIN CHAR_MAX MB_LEN_MAX SHRT_MIN SHRT_MAX USHRT_MAX
INT_MIN INT_MAX UINT_MAX LONG_MIN LONG_MAX ULONG_MAX LLONG_MIN LLONG_MAX ULLONG_MAX PATH_MAX NAME_MAX
setlocale localeconv fpclassify isfinite isinf isnan isnormal signbit isgreater isgreaterequal isless
islessequal islessgreater isunordered HUGE_VAL HUGE_VALF HUGE_VALL INFINITY NAN MATH_ERRNO MATH_ERREXCEPT
math_errhandling MAXFLOAT HUGE M_E M_LOG2E M_LOG10E M_LN2 M_LN10 M_PI M_PI_2 M_PI_4 M_1_PI M_2_PI M_2_SQRTPI
M_SQRT2 M_SQRT1_2 setjmp longjmp sigsetjmp siglongjmp jmp_buf sigjmp_buf signal raise kill sigaction
sigemptyset sigfillset sigaddset sigdelset sigismember sigprocmask sigsuspend sigwait alarm pause SIG_DFL
SIG_ERR SIG_IGN va_list va_start va_arg va_end va_copy offsetof unreachable bool true false static_assert
alignas alignof noreturn thread_local memory_order kill_dependency atomic_init atomic_flag atomic_thread_fence
atomic_signal_fence atomic_is_lock_free atomic_store atomic_load atomic_exchange atomic_fetch_add
atomic_fetch_sub atomic_fetch_or atomic_fetch_xor atomic_fetch_and stdin stdout stderr EOF BUFSIZ FILENAME_MAX
FOPEN_MAX L_tmpnam SEEK_CUR SEEK_END SEEK_SET TMP_MAX FILE remove rename tmpfile tmpnam fclose fflush fopen
freopen setbuf setvbuf fprintf fscanf printf scanf snprintf sprintf sscanf vfprintf vfscanf vprintf vscanf
vsnprintf vsprintf vsscanf fgetc fgets fputc fputs getc getchar gets putc putchar puts ungetc fread fwrite
fgetpos fseek fsetpos ftell rewind clearerr feof ferror perror fileno fdopen popen pclose getline getdelim
dprintf asprintf vasprintf fmemopen open_memstream ctermid tempnam flockfile funlockfile getw putw
EXIT_FAILURE EXIT_SUCCESS MB_CUR_MAX RAND_MAX atof atoi atol atoll strtod strtof strtold strtol strtoll
strtoul strtoull rand srand random srandom initstate setstate drand48 erand48 lrand48 nrand48 mrand48
jrand48 srand48 seed48 lcong48 aligned_alloc calloc free malloc realloc reallocarray alloca posix_memalign
valloc abort atexit at_quick_exit exit _Exit quick_exit getenv setenv unsetenv putenv clearenv system
mkstemp mkdtemp mktemp realpath bsearch qsort abs labs llabs div ldiv lldiv mblen mbtowc wctomb mbstowcs
wcstombs memcpy memmove memset memcmp memchr memccpy memrchr mempcpy strcpy strncpy strcat strncat strcmp
strncmp strcoll strxfrm strchr strcspn strpbrk strrchr strspn strstr strtok strtok_r strerror strerror_r
strlen strnlen strdup strndup strsep strsignal stpcpy stpncpy strcasecmp strncasecmp bzero bcmp bcopy index
rindex ffs ffsl ffsll explicit_bzero memset_explicit strlcpy strlcat clock difftime mktime time timespec_get
asctime ctime gmtime localtime strftime strptime CLOCKS_PER_SEC TIME_UTC tzset tzname timezone daylight
nanosleep mbrtoc16 c16rtomb mbrtoc32 c32rtomb mbrtoc8 c8rtomb WCHAR_MIN WCHAR_MAX WEOF fwprintf fwscanf
swprintf swscanf vfwprintf vfwscanf vswprintf vswscanf vwprintf vwscanf wprintf wscanf fgetwc fgetws fputwc
fputws fwide getwc getwchar putwc putwchar ungetwc wcstod wcstof wcstold wcstol wcstoll wcstoul wcstoull
wcscpy wcsncpy wmemcpy wmemmove wcscat wcsncat wcscmp wcscoll wcsncmp wcsxfrm wmemcmp wcschr wcscspn
wcspbrk wcsrchr wcsspn wcsstr wcstok wmemchr wcslen wmemset wcsftime btowc wctob mbsinit mbrlen mbrtowc
wcrtomb mbsrtowcs wcsrtombs iswalnum iswalpha iswblank iswcntrl iswdigit iswgraph iswlower iswprint
iswpunct iswspace iswupper iswxdigit iswctype wctype towlower towupper towctrans wctrans thrd_create
thrd_equal thrd_current thrd_sleep thrd_yield thrd_exit thrd_detach thrd_join mtx_init mtx_lock
mtx_timedlock mtx_trylock mtx_unlock mtx_destroy cnd_init cnd_signal cnd_broadcast cnd_wait cnd_timedwait
cnd_destroy tss_create tss_get tss_set tss_delete call_once once_flag ONCE_FLAG_INIT TSS_DTOR_ITERATIONS
DECIMAL_DIG PTRDIFF_MIN PTRDIFF_MAX SIZE_MAX WINT_MIN WINT_MAX BIG_ENDIAN LITTLE_ENDIAN PDP_ENDIAN BYTE_ORDER
be16toh be32toh be64toh htobe16 htobe32 htobe64 htole16 htole32 htole64 le16toh le32toh le64toh isalnum_l
isalpha_l isascii_l isblank_l iscntrl_l isdigit_l isgraph_l islower_l isprint_l ispunct_l isspace_l isupper_l
isxdigit_l toascii_l tolower_l toupper_l sigmask L_ctermid P_tmpdir NGREG NSIG NFDBITS MINSIGSTKSZ SIGSTKSZ
WCONTINUED WEXITED WEXITSTATUS WIFCONTINUED WIFEXITED WIFSIGNALED WIFSTOPPED WNOHANG WNOWAIT WSTOPPED
WSTOPSIG WTERMSIG WUNTRACED WCOREDUMP MAX_CANON MAX_INPUT PIPE_BUF
a64l arc4random arc4random_buf arc4random_uniform asctime_r clearerr_unlocked clock_getcpuclockid clock_getres
clock_gettime clock_nanosleep clock_settime ctime_r drand48_r duplocale dysize ecvt ecvt_r erand48_r fcvt fcvt_r
feof_unlocked ferror_unlocked fflush_unlocked fgetc_unlocked fileno_unlocked fputc_unlocked fread_unlocked
freelocale fseeko ftello ftrylockfile fwrite_unlocked gcvt getc_unlocked getchar_unlocked getloadavg getsubopt
gmtime_r gsignal imaxabs initstate_r isinff isinfl isnanf isnanl iswalnum_l iswalpha_l iswblank_l iswcntrl_l
iswctype_l iswdigit_l iswgraph_l iswlower_l iswprint_l iswpunct_l iswspace_l iswupper_l iswxdigit_l jrand48_r killpg
l64a lcong48_r lgamma_r lgammaf_r lgammal_r localtime_r lrand48_r mbsnrtowcs mkstemps mrand48_r newlocale nrand48_r
on_exit open_wmemstream pselect psiginfo psignal putc_unlocked putchar_unlocked qecvt qecvt_r qfcvt qfcvt_r qgcvt
rand_r random_r renameat rpmatch seed48_r setbuffer setlinebuf setstate_r sigaltstack sigblock siggetmask
siginterrupt sigpending sigqueue sigreturn sigsetmask sigstack sigtimedwait sigwaitinfo srand48_r srandom_r ssignal
strcasecmp_l strcoll_l strerror_l strftime_l strncasecmp_l strtoimax strtoq strtoumax strtouq strxfrm_l timegm
timelocal timer_create timer_delete timer_getoverrun timer_gettime timer_settime tmpnam_r towctrans_l towlower_l
towupper_l uselocale vdprintf wcpcpy wcpncpy wcscasecmp wcscasecmp_l wcscoll_l wcsdup wcsncasecmp wcsncasecmp_l
wcsnlen wcsnrtombs wcstoimax wcstoumax wcsxfrm_l wctrans_l wctype_l
access close dup dup2 execl execle execlp execv execve execvp _exit fork getpid getppid getuid geteuid getgid
getegid getcwd chdir rmdir unlink link symlink readlink lseek read write pipe sleep usleep isatty ttyname
sysconf pathconf fsync truncate ftruncate optarg optind opterr optopt getopt environ open creat fcntl stat
fstat lstat chmod fchmod mkdir umask mknod mkfifo opendir readdir closedir poll select ioctl mmap munmap
dlopen dlsym dlclose dlerror syslog openlog closelog htons htonl ntohs ntohl socket bind listen accept
connect send recv shutdown F_OK R_OK W_OK X_OK STDIN_FILENO STDOUT_FILENO STDERR_FILENO
lconv timespec timeval itimerspec tm sigevent sigval sigcontext drand48_data random_data fd_set u_char u_int
u_long u_short ulong ushort
ACCESSPERMS ALLPERMS DEFFILEMODE DIR DTTOIF FAPPEND FASYNC FFSYNC FNDELAY FNONBLOCK IFTODT MAXNAMLEN WCOREFLAG acct
alphasort brk chown chroot closefrom confstr crypt daemon dirfd endusershell faccessat fchdir fchmodat fchown
fchownat fdatasync fdopendir fexecve flock fpathconf fstatat futimens getdirentries getdomainname getdtablesize
getentropy getgroups gethostid gethostname getlogin getlogin_r getpagesize getpass getpgid getpgrp getsid
getusershell getwd idtype lchmod lchown linkat lockf mkdirat mkfifoat mknodat nfds nice openat pollfd posix_fadvise
posix_fallocate pread profil pwrite readdir_r readlinkat revoke rewinddir rusage sbrk scandir seekdir setdomainname
setegid seteuid setgid sethostid sethostname setlogin setpgid setpgrp setregid setreuid setsid setuid setusershell
symlinkat sync syscall tcgetpgrp tcsetpgrp telldir ttyname_r ttyslot ualarm ucontext_t unlinkat utimensat vfork
vhangup wait wait3 wait4 waitid waitpid
""".split())

# X where X_t (NAME_t) is a type of the C or C++ library, POSIX or glibc.
_TYPES_T = frozenset("""
size ssize rsize ptrdiff max_align wchar wint wctrans wctype mbstate char8 char16 char32 nullptr time clock
clockid timer fpos div ldiv lldiv imaxdiv fenv fexcept float double sig_atomic errno error constraint_handler
thrd mtx cnd tss tss_dtor thrd_start off off64 loff pid uid gid mode dev ino ino64 nlink blksize blkcnt
fsblkcnt fsfilcnt id key useconds suseconds socklen sa_family in_addr in_port pthread pthread_attr
pthread_mutex pthread_mutexattr pthread_cond pthread_condattr pthread_key pthread_once pthread_rwlock
pthread_spinlock pthread_barrier locale iconv regex regoff glob wordexp posix_spawnattr
posix_spawn_file_actions sigset siginfo stack sem mqd caddr daddr fd_mask quad u_quad register cpu_set
ucontext mcontext greg gregset fpregset sighandler comparison_fn cookie_io_functions u_int8 u_int16 u_int32
u_int64 atomic_flag memory_order sig fsid sigevent sigval
""".split())

# Macros GCC and Clang predefine outside the reserved namespace (gnu modes: gcc -dM -E), and their
# historical kin on other hosts.
_PLATFORM = frozenset("""
linux unix i386 i486 i586 i686 sun sparc mips vax m68k mc68000 hppa powerpc PPC WIN32 WIN64 WINNT
""".split())

# Headers a NAME.h beside them would shadow: the generated folder is on the consumer's include
# path (aofc_generate), searched before the system's, and some file systems ignore case.
_HEADERS = frozenset("""
assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal stdalign stdarg
stdatomic stdbit stdbool stdckdint stddef stdint stdio stdlib stdnoreturn string tgmath threads time uchar
wchar wctype aio cpio dirent dlfcn fcntl fmtmsg fnmatch ftw glob grp iconv langinfo libgen monetary mqueue
ndbm netdb nl_types poll pthread pwd regex sched search semaphore spawn strings syslog tar termios trace
ulimit unistd utime utmp utmpx wordexp alloca malloc memory features endian byteswap getopt error err
sysexits execinfo elf link
""".split())

# Prefixes the C standard reserves for macros of its headers: NAME_... under them (NAME_OK, NAME_R, ...)
# may be replaced by a macro the header has or will have; and the prefixes of the core's and Eigen's macros.
_MACRO_PREFIXES = frozenset("SIG LC FE FP TIME ATOMIC FLT DBL LDBL AOFC EIGEN".split())
_FUNCTION_PREFIXES = frozenset("atomic memory memory_order cnd mtx thrd tss".split())
# Forms the C standard reserves for its own macros and types (errno's E..., <signal.h>'s SIG...,
# <inttypes.h>'s PRI.../SCN..., <stdint.h>'s INT.../UINT... macros and int..._t/uint..._t types).
_RESERVED_FORMS = (
    (r"E[0-9A-Z]\w*", "has the form of an <errno.h> macro (E and a digit or a capital)"),
    (r"SIG_?[A-Z]\w*", "has the form of a <signal.h> macro (SIG or SIG_ and a capital)"),
    (r"(LC|FE|FP|TIME|ATOMIC|FLT|DBL|LDBL)_[A-Z]\w*", "has the form of a C library macro (LC_, FE_, FP_, TIME_, "
     "ATOMIC_, FLT_, DBL_ or LDBL_ and a capital)"),
    (r"(atomic|memory_order|cnd|mtx|thrd|tss)_[a-z]\w*", "has the form of a C library function (atomic_, "
     "memory_order_, cnd_, mtx_, thrd_ or tss_ and a lowercase letter)"),
    (r"[A-Z0-9_]*_(MAX|MIN)", "has the form of a <limits.h> macro (capitals ending in _MAX or _MIN)"),
    (r"(SA|SI|SS|BUS|CLD|FPE|ILL|POLL|SEGV|TRAP|CLOCK|TIMER|FD|XATTR|PTHREAD)_[A-Z0-9]\w*"
     r"|(sa|si|sigev|sival|uc|tm|tv|pthread)_\w*",
     "has the form of a POSIX name of <signal.h>, <time.h>, <pthread.h> or <sys/select.h> (SA_, SI_, ..., CLOCK_, "
     "FD_, PTHREAD_; sa_, si_, tm_, pthread_, ...)"),
    (r"(O|S|AT|DT|F|LOCK|POLL|POSIX|SCHED|UTIME|W|WAIT|P|L)_[A-Z0-9]\w*|(st|d|sched)_\w*|POLL[A-Z]+|S_I\w*",
     "has the form of a POSIX name of <fcntl.h>, <sys/stat.h>, <dirent.h>, <poll.h>, <sched.h> or <sys/wait.h> "
     "(O_, S_, AT_, DT_, F_, POLL, SCHED_, W_ ...; st_, d_, sched_)"),
    (r"(PRI|SCN)[a-zX]\w*", "has the form of an <inttypes.h> macro (PRI or SCN and a lowercase letter or X)"),
    (r"U?INT\w*", "makes NAME_N_C, a <stdint.h> macro form (INT or UINT ..._C)"),
    (r"u?int\w*", "makes NAME_t, a <stdint.h> type form (int or uint ..._t)"),
)


# What NAME.h, NAME.hpp and NAME.cpp append to NAME (besides NAME_STATUS_ and each aofc::Status
# name); tests/python/test_c_api_names.py keeps it equal to what the generated text holds.
_SUFFIXES = tuple("""
R N_C N_YBAR N1 N2 N_M N_E N_Z N_V N_MU N_W LEN_V_HIST LEN_Y_HIST NN_SPACING ACT_DELAY HCAP DCAP N_F DT DESIGN_ID
STORAGE_BYTES STORAGE_ALIGN ALIGNED_ OK E_NONFINITE E_OUT_OF_RANGE E_CAPACITY E_NOT_INITIALISED E_MISMATCH
E_NULL_POINTER E_MISALIGNED FRAME_BYTES FRAME_VERSION NOEXCEPT_ LOAD_ real t telemetry_t checkpoint_t init step
status telemetry engage reset save restore frame
""".split())


def _generated(name: str) -> list[str]:
    """Every identifier the generated files make from NAME, NAME itself aside."""
    return [f"{name}_{s}" for s in _SUFFIXES] + [f"{name}_STATUS_{s}" for s in spec.Status.__members__]


def _refusal(name: str) -> str | None:
    """Why NAME cannot be a generated name, or None."""
    if name in _GENERATED or name in ("aofc", "std", "Eigen", "main", "NULL"):
        return "is a name the generated code uses (aofc, std, Eigen, main, NULL, and NAME.cpp's T, Ctl, api, get)"
    if name in C_KEYWORDS:
        return "is a C or C++ keyword"
    if name.startswith("_") or "__" in name:
        return "is reserved for the implementation (a leading _, or __ anywhere)"
    if re.match(r"(AOFC|EIGEN)(_|$)", name):
        return "takes the prefix of the core's or Eigen's macros (AOFC_, EIGEN_)"
    if name in _C_LIBRARY:
        return "is a name of the C library (a function, macro or object of its headers)"
    if name in _TYPES_T:
        return f"makes NAME_t = {name}_t, a type of the C library or POSIX"
    if name in _PLATFORM:
        return "is a macro compilers predefine (gcc -dM -E: linux, unix, ...)"
    if name.lower() in _HEADERS:
        return f"would make {name}.h shadow the system header <{name.lower()}.h> on the include path"
    if name in _MACRO_PREFIXES:
        return f"makes {name}_OK, {name}_R, ...: the C library's {name}_ macro prefix"
    if name in _FUNCTION_PREFIXES:
        return f"makes {name}_init, {name}_t, ...: the C library's {name}_ prefix"
    for form, why in _RESERVED_FORMS:
        if re.fullmatch(form, name):
            return why
    clash = [g for g in _generated(name) if g in _C_LIBRARY]
    if clash:
        return f"makes {clash[0]}, a name of the C library"
    return None


#: The scalar types of the generated code, and their sizes in bytes.
SCALARS = {"double": 8, "float": 4}
# aofc::Controller's storage: the magic word's slot and the alignment (c_api.hpp kOffset).
_OFFSET = 16
_ALIGN = 16


def check_name(name) -> str:
    """``name`` if it can be a generated name (a C identifier none of the generated code, the C and
    C++ languages and libraries claim); else ValueError ``name: ... why``."""
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name, re.ASCII):
        raise ValueError(f"name: {name!r} is not a C identifier (letters, digits, _; not starting with a digit)")
    why = _refusal(name)
    if why is not None:
        raise ValueError(f"name: {name!r} {why}")
    return name


def capacities(design: Design) -> tuple[int, int]:
    """The smallest ring capacities (HCAP, DCAP) ``aofc::Traits`` and ``Params::validate`` accept
    for this design: the NN history (n1, nn_spacing and both history lengths) and the delay line."""
    sz = design.sizes
    hcap = max(design.n1, design.nn_spacing, sz["len_y_hist"], sz["len_v_hist"])
    dcap = max(1, design.act_delay)
    return hcap, dcap


# AOFC_PARAMS_FILTER: the fields of aofc::FilterParams (none where FCAP = 0).
_FILTER_PARAMS = ("Phi_h", "Gamma_h", "c_h", "d_h", "Phi_F", "Gamma_F", "c_F", "gamma_c_dt")


def _eigen(n: int, s: int) -> tuple[int, int]:
    """(size, alignment) of a fixed-size Eigen matrix of n scalars of s bytes as aofc::Traits
    declares them (Eigen::DontAlign: the scalar's alignment; an empty one is 1 byte)."""
    if n == 0:
        return 1, 1
    return n * s, s


def _struct(members: Sequence[tuple[int, int]]) -> tuple[int, int]:
    off, align = 0, 1
    for size, a in members:
        off = -(-off // a) * a + size
        align = max(align, a)
    return -(-off // align) * align, align


def storage_bytes(design: Design, scalar: str = "double", lanes: bool = True) -> int:
    """Bytes of ``NAME_t``: the magic word's 16-byte slot and ``aofc::Controller<Traits>`` as laid
    out with Eigen's 16-byte alignment (exact on x86-64 and aarch64; an upper bound wherever
    alignments are smaller). ``lanes``: for a target with vector registers (the core's AOFC_LANES,
    GCC or Clang with SSE2 or NEON), which holds λ_V and g_V as pairs too; NAME.h picks by the same
    test. NAME.cpp static_asserts that the controller fits."""
    s = SCALARS[scalar]
    sz = dict(design.sizes)
    hcap, dcap = capacities(design)

    def n(shape) -> int:
        return int(np.prod(spec.shape(shape, sz), dtype=np.int64))

    # FCAP = n_f: the filter's fields and states are the base classes FilterParams and StateFilter
    # (first in memory), empty for a paper design; so are TelemetryFilter and filter_bound_.
    n_f = design.filter_order
    filt = n_f > 0
    kinds = {"count": (4, 4), "flag": (1, 1)}
    bytes_ = {"adaptation", "filter_order"}  # std::int8_t counts
    core = [p for p in spec.PARAMS if p.name not in _FILTER_PARAMS]
    fields = [(_eigen(n(p.shape), s) if p.shape else (s, s)) for p in spec.PARAMS if p.name in _FILTER_PARAMS]
    params = _struct(([_struct(fields)] if filt else [])
                     + [(1, 1) if p.name in bytes_ else kinds[p.kind] if p.kind in kinds else (s, s) if not p.shape
                        else _eigen(n(p.shape), s) for p in core])
    bounds = _struct([(s, s)] * 4)  # aofc::StateBounds
    state = _struct(([_struct([_eigen(n_f, s), _eigen(n_f * sz["n_w"], s)])] if filt else [])
                    + [_eigen(design.r, s), _eigen(design.n_c, s), _eigen(sz["n_e"], s), _eigen(sz["n_w"], s),
                       _eigen(sz["n_mu"] * design.n2, s), _eigen(hcap, s), _eigen(hcap, s), _eigen(dcap, s),
                       (4, 4), (4, 4), (s, s), (s, s), (s, s), (1, 1)])  # aofc::State
    n_tel = len(spec.TELEMETRY) - (0 if filt else 2)  # Delta_h_hat, eps stored only with a filter
    tel = _struct([(s, s)] * n_tel + [(4, 4)])
    # + v_s_bound_, rejections_, ready_ (and v_near_ in its padding), filter_bound_; with vector
    # registers (x86-64, aarch64) also taps_ (n_v + n1 - 1 ints) after rejections_, zero_anchors_
    # (in padding), and last v_rows_ (λ_V and g_V as pairs), rows_ (linear_rows.hpp: the rows
    # over x_RM, Ê and z, two to a pair, by column), aligned to a pair, and in_max_ (2 + n_ybar)
    taps = [(4 * (sz["n_v"] + design.n1 - 1), 4)] if lanes else []
    r, n_m, n_e, n_z = design.r, sz["n_m"], sz["n_e"], sz["n_z"]
    pairs = ((2 + n_m + 1) // 2) * r + ((r + 1) // 2) * r + ((n_e + 2) // 2) * n_e + ((n_e + 1) // 2) * n_z
    packed = [(2 * sz["n_mu"] * 2 * s, 2 * s), (pairs * 2 * s, 2 * s), ((2 + design.n_ybar) * s, s)] if lanes else []
    ctl, _ = _struct([params, bounds, state, tel, (s, s), (4, 4)] + taps + [(1, 1)] + ([(s, s)] if filt else [])
                     + packed)
    return -(-(_OFFSET + ctl) // _ALIGN) * _ALIGN


def _hex(x: float, scalar: str) -> str:
    """An exact C/C++ literal of x (already representable in ``scalar``)."""
    if math.isinf(x):
        return ("-" if x < 0 else "") + ("std::numeric_limits<Scalar>::infinity()")
    h = float(x).hex()
    if scalar == "float":
        m = re.fullmatch(r"(-?0x[01])\.?([0-9a-f]*)p([+-]\d+)", h)
        assert m, h
        frac = m.group(2).rstrip("0")
        return f"{m.group(1)}{'.' + frac if frac else ''}p{m.group(3)}f"
    return h


def _values(design: Design, scalar: str) -> dict[str, np.ndarray]:
    out = {}
    for p in spec.PARAMS:
        a = np.asarray(design.params[p.name], dtype=np.float64).reshape(-1)
        if scalar == "float" and p.kind in ("real", "bound"):
            with np.errstate(over="ignore"):
                f = a.astype(np.float32).astype(np.float64)  # round to nearest, as static_cast<float>
            if p.kind == "real" and not np.all(np.isfinite(f)):
                raise ValueError(f"{p.name}: a value beyond the float range (|x| > 3.4e38)")
            a = f
        out[p.name] = a
    return out



@cache
def _template(fname: str) -> Template:
    return Template((_TEMPLATES / fname).read_text(encoding="ascii"))


def _fill(fname: str, **fields: object) -> str:
    """The template ``c_api_template/fname`` with every ``${field}`` replaced. The fields given must
    be exactly the template's (KeyError otherwise): a template and its caller cannot drift apart."""
    t = _template(fname)
    used = {m.group("named") or m.group("braced") for m in t.pattern.finditer(t.template)} - {None}
    if used != fields.keys():
        raise KeyError(f"{fname}: fields {sorted(used ^ fields.keys())} are given or used, not both")
    return t.substitute({k: str(v) for k, v in fields.items()})


def _hpp(design: Design, name: str, scalar: str, source: str) -> str:
    r, n_c, n_ybar, n1, n2 = design.dims
    sz = design.sizes
    hcap, dcap = capacities(design)
    vals = _values(design, scalar)
    data = []
    for p in spec.PARAMS:
        a = vals[p.name]
        if p.kind == "count":
            data.append(f"inline constexpr int {p.name} = {int(a[0])};")
        elif p.kind == "flag":
            data.append(f"inline constexpr bool {p.name} = {'true' if a[0] else 'false'};")
        elif not p.shape:
            data.append(f"inline constexpr Scalar {p.name} = {_hex(float(a[0]), scalar)};")
        else:
            shape = spec.shape(p.shape, sz)
            body = ", ".join(_hex(float(x), scalar) for x in a) if a.size else "0"
            data.append(f"inline constexpr Scalar {p.name}[{max(a.size, 1)}] = {{{body}}};  // {shape}")
    return _fill(
        "NAME.hpp.in", name=name, source=source, version=__version__, scalar=scalar,
        literals="hexadecimal literals" if scalar == "double" else "the doubles rounded to nearest float",
        r=r, n_c=n_c, n_ybar=n_ybar, n1=n1, n2=n2, hcap=hcap, dcap=dcap, nn_spacing=design.nn_spacing,
        len_v_hist=sz["len_v_hist"], len_y_hist=sz["len_y_hist"], act_delay=design.act_delay,
        filter_order=design.filter_order, adaptation=repr(design.adaptation), dt=float(design.dt).hex(),
        rate_hz=f"{1.0 / design.dt:.6g}", data="\n".join(data))


def _c_decl(entry_shape: tuple[str, ...], sz) -> str:
    """A checkpoint entry's C declarator: a "1" entry is a scalar, a vector an array (length 1 if empty)."""
    shape = spec.shape(entry_shape, sz)
    if entry_shape == ("1",):
        return ""
    if len(shape) == 2 and shape[0] * shape[1] > 0:
        return f"[{shape[0]}][{shape[1]}]"
    if len(shape) == 2:
        return "[1]"
    return f"[{max(shape[0], 1)}]"



def _checkpoint_entries(design: Design, P: str) -> list[str]:
    sz = design.sizes
    entries = []
    for e in spec.STATE:
        empty = int(np.prod(spec.shape(e.shape, sz))) == 0
        note = "  /* size 0 here: placeholder */" if empty else ""
        entries.append(f"    {P}_real {e.name}{_c_decl(e.shape, sz)};{note}")
    return entries


def _h(design: Design, name: str, scalar: str, source: str, checkpoint_of: str | None = None) -> str:
    r, n_c, n_ybar, n1, n2 = design.dims
    sz = design.sizes
    hcap, dcap = capacities(design)
    P = name  # prefix of every C name
    consts = [("R", r), ("N_C", n_c), ("N_YBAR", n_ybar), ("N1", n1), ("N2", n2)]
    consts += [(k.upper(), sz[k]) for k in ("n_m", "n_e", "n_z", "n_v", "n_mu", "n_w", "len_v_hist", "len_y_hist")]
    consts += [("NN_SPACING", design.nn_spacing), ("ACT_DELAY", design.act_delay), ("HCAP", hcap), ("DCAP", dcap),
               ("N_F", design.filter_order)]
    # every bit, then REJECTED (their union)
    status = [f"#define {P}_STATUS_{st_name} 0x{int(st):X}u" for st_name, st in spec.Status.__members__.items()]
    if checkpoint_of is None:
        typedef = "typedef struct {\n" + "\n".join(_checkpoint_entries(design, P)) + \
            f"\n    int32_t nn_spacing;\n    int32_t act_delay;\n}} {P}_checkpoint_t;"
    else:   # the same entries as channel checkpoint_of's: one type, so save and restore link once
        typedef = f'#include "{checkpoint_of}.h"\ntypedef {checkpoint_of}_checkpoint_t {P}_checkpoint_t;'
    return _fill(
        "NAME.h.in", name=name, P=P, source=source, version=__version__, scalar=scalar, align=_ALIGN,
        dimensions="\n".join(f"#define {P}_{k} {v}" for k, v in consts), dt=float(design.dt).hex(),
        rate_hz=f"{1.0 / design.dt:.6g}", design_id=design_id(design),
        storage_bytes_lanes=storage_bytes(design, scalar),
        storage_bytes_scalar=storage_bytes(design, scalar, lanes=False),
        status_bits="\n".join(status), telemetry_fields="\n".join(f"    {P}_real {t};" for t in spec.TELEMETRY),
        checkpoint_typedef=typedef, frame_bytes=telemetry.FRAME_BYTES, frame_version=telemetry.VERSION)


def _cpp(design: Design, name: str, scalar: str, source: str) -> str:
    return _fill("NAME.cpp.in", name=name, P=name, source=source, version=__version__)


def design_id(design: Design) -> str:
    """The first 16 hex digits of the SHA-256 of the dimensions and every parameter's bits: the
    same design gives the same generated text, and a flight log can name the design it flew."""
    h = hashlib.sha256(repr((design.dims, design.nn_spacing, design.act_delay, design.dt)).encode())
    for p in spec.PARAMS:
        h.update(np.ascontiguousarray(design.params[p.name], dtype="<f8").tobytes())
    return h.hexdigest()[:16]


def _source(design: Design) -> str:
    """How the generated files name their design: its id and dimensions."""
    return f"{design_id(design)} ((r, n_c, n_ybar, n1, n2) = {design.dims})"


def generate(design: Design, name: str, scalar: str = "double") -> dict[str, str]:
    """The generated files' text, ``{"NAME.hpp": ..., "NAME.h": ..., "NAME.cpp": ...}``, without
    writing anything; the same checks as :func:`aofc_rt.export.write`."""
    if not isinstance(design, Design):
        raise TypeError(f"design: must be an aofc_rt.design.Design, got {type(design).__name__}")
    check_name(name)
    if scalar not in SCALARS:
        raise ValueError(f"scalar: must be 'double' or 'float', got {scalar!r}")
    validate(design)  # refused here as Controller(design) refuses it: "field: condition"
    source = _source(design)
    return {f"{name}.hpp": _hpp(design, name, scalar, source), f"{name}.h": _h(design, name, scalar, source),
            f"{name}.cpp": _cpp(design, name, scalar, source)}




# What NAME.h and NAME.c of several channels append to NAME beyond the single API's names
# (NAME_N_YBAR_I and NAME_YBAR_OFFSET_I per channel I, NAME_chI the channels' own prefixes).
_MULTI_SUFFIXES = ("N_CHANNELS", "N_YBAR_EACH", "YBAR_OFFSET_EACH", "usable_", "real_check_")


def _channel_name(name: str, i: int) -> str:
    ch = f"{name}_ch{i}"
    try:
        return check_name(ch)
    except ValueError as exc:
        raise ValueError(f"name: {name!r} leaves no room for the channel suffix _ch{i}: {exc}") from None


def generate_channels(designs: Sequence[Design], name: str, scalar: str = "double") -> dict[str, str]:
    """The text of one C API of N channels (N designs at one ``dt``), without writing anything:
    ``NAME_chI.hpp``, ``NAME_chI.h`` and ``NAME_chI.cpp`` for each channel I (:func:`generate` of
    ``designs[I]`` under the name ``NAME_chI``), then ``NAME.h`` and ``NAME.c`` (C99) over them:
    ``NAME_step(ctl, y_com[N], y[N], ybar, u[N])`` as :class:`aofc_rt.MultiController` steps them.

    Refused (ValueError naming the channel, ``designs[I].field: ...``): no design, designs of
    different ``dt``, a design ``Controller`` refuses; a bad name, or one that leaves no room for the
    suffix ``_chI`` (each ``NAME_chI`` is checked as :func:`check_name` checks a name)."""
    designs = _channels(designs)
    check_name(name)
    clash = [g for g in (f"{name}_{s}" for s in _MULTI_SUFFIXES) if g in _C_LIBRARY]
    if clash:
        raise ValueError(f"name: {name!r} makes {clash[0]}, a name of the C library")
    names = [_channel_name(name, i) for i in range(len(designs))]
    if scalar not in SCALARS:
        raise ValueError(f"scalar: must be 'double' or 'float', got {scalar!r}")
    files: dict[str, str] = {}
    layouts: dict[tuple[str, ...], str] = {}   # a checkpoint's entries -> the first channel with them
    for i, (d, ch) in enumerate(zip(designs, names)):
        try:
            files.update(generate(d, ch, scalar))
        except ValueError as exc:
            raise ValueError(f"designs[{i}].{exc}") from None
        # A channel whose checkpoint has an earlier channel's entries (same sizes) takes its type.
        layout = tuple(_checkpoint_entries(d, "P"))
        if layout in layouts:
            files[f"{ch}.h"] = _h(d, ch, scalar, _source(d), checkpoint_of=layouts[layout])
        else:
            layouts[layout] = ch
    files[f"{name}.h"] = _multi_h(designs, name, names, scalar)
    files[f"{name}.c"] = _multi_c(designs, name, names)
    return files


def _multi_h(designs: Sequence[Design], name: str, names: Sequence[str], scalar: str) -> str:
    P = name
    offsets = np.concatenate([[0], np.cumsum([d.n_ybar for d in designs])]).astype(int)
    ybar = []
    for i, d in enumerate(designs):
        ybar += [f"#define {P}_N_YBAR_{i} {d.n_ybar}", f"#define {P}_YBAR_OFFSET_{i} {offsets[i]}"]
    ybar += [f"#define {P}_N_YBAR_EACH {{{', '.join(str(d.n_ybar) for d in designs)}}}",
             f"#define {P}_YBAR_OFFSET_EACH {{{', '.join(str(o) for o in offsets[:-1])}}}"]
    listing = "\n".join(f"     channel {i}: {ch}.h, design {design_id(d)} ((r, n_c, n_ybar, n1, n2) = {d.dims})"
                        for i, (d, ch) in enumerate(zip(designs, names)))
    status = [f"#define {P}_STATUS_{st_name} 0x{int(st):X}u" for st_name, st in spec.Status.__members__.items()]
    return _fill(
        "MULTI.h.in", name=name, P=P, version=__version__, n=len(designs), scalar=scalar, channel_list=listing,
        align=_ALIGN,
        includes="\n".join(f'#include "{ch}.h"' for ch in names), n_ybar=int(offsets[-1]),
        ybar_macros="\n".join(ybar), dt=float(designs[0].dt).hex(), rate_hz=f"{1.0 / designs[0].dt:.6g}",
        storage_members="\n".join(f"    {ch}_t ch{i};" for i, ch in enumerate(names)),
        checkpoint_members="\n".join(f"    {ch}_checkpoint_t ch{i};" for i, ch in enumerate(names)),
        telemetry_fields="\n".join(f"    {P}_real {t};" for t in spec.TELEMETRY),
        status_bits="\n".join(status), frame_bytes=telemetry.FRAME_BYTES, frame_version=telemetry.VERSION)


def _multi_c(designs: Sequence[Design], name: str, names: Sequence[str]) -> str:
    P = name
    ch = list(enumerate(names))

    def lines(fmt: str) -> str:
        return "\n".join(fmt.format(i=i, ch=c, P=P) for i, c in ch)

    checks = []
    for i, c in ch:
        checks += [f"#if {c}_N_YBAR != {P}_N_YBAR_{i} || {c}_FRAME_BYTES != {P}_FRAME_BYTES || "
                   f"{c}_STORAGE_ALIGN != {P}_ch0_STORAGE_ALIGN",
                   f'#error "{name}.c: {c}.h does not match {name}.h: regenerate them together"', "#endif",
                   f"typedef char {P}_real_check_{i}_[sizeof({c}_real) == sizeof({P}_real) ? 1 : -1];"]
    copy = "".join(f"        out->{t} = t.{t};\n" for t in [*spec.TELEMETRY, "status"])
    return _fill(
        "MULTI.c.in", name=name, P=P, version=__version__, layout_checks="\n".join(checks),
        init_channels=lines("        rc = {ch}_init(&c->ch{i});\n"
                            "        if (rc != {P}_OK && failed < 0) {{\n"
                            "            code = rc;\n"
                            "            failed = {i};\n"
                            "        }}"),
        step_channels=lines("    u[{i}] = {ch}_step(&c->ch{i}, y_com != NULL ? y_com[{i}] : missing,\n"
                            "           y != NULL ? y[{i}] : missing,\n"
                            "           ybar != NULL ? ybar + {P}_YBAR_OFFSET_{i} : NULL);"),
        status_cases=lines("    case {i}: return {ch}_status(&c->ch{i});"),
        telemetry_cases=lines("    case {i}: {{\n"
                              "        {ch}_telemetry_t t;\n"
                              "        {ch}_telemetry(&c->ch{i}, &t);\n"
                              + copy.replace("{", "{{").replace("}", "}}") +
                              "        return;\n"
                              "    }}"),
        telemetry_none="\n".join(f"        out->{t} = ({P}_real)0;" for t in spec.TELEMETRY),
        engage_channels=lines("    if (channel == -1 || channel == {i}) {ch}_engage(&c->ch{i}, on);"),
        reset_channels=lines("    {ch}_reset(&c->ch{i});"),
        save_channels=lines("    if ((rc = {ch}_save(&c->ch{i}, &out->ch{i})) != {P}_OK) return rc;"),
        spare_members=lines("        {ch}_t ch{i};"),
        now_members=lines("        {ch}_checkpoint_t ch{i};"),
        restore_checks=lines("    if ((rc = {ch}_save(&c->ch{i}, &now.ch{i})) != {P}_OK) return rc;\n"
                             "    if ((rc = {ch}_init(&spare.ch{i})) != {P}_OK) return rc;\n"
                             "    if ((rc = {ch}_restore(&spare.ch{i}, &in->ch{i})) != {P}_OK) return rc;"),
        restore_takes=lines("    if ((rc = {ch}_restore(&c->ch{i}, &in->ch{i})) != {P}_OK) return rc;"),
        frame_cases=lines("    case {i}: return {ch}_frame(&c->ch{i}, seq, buf, cap);"))

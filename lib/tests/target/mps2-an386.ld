/* QEMU's mps2-an386 (Cortex-M4, the AN385 memory map): ZBT SSRAM1, 4 MB at
 * 0x00000000, holds the image (QEMU loads the ELF there and boots from the
 * vector table at 0); ZBT SSRAM2/3, 4 MB at 0x20000000, is the RAM. The
 * stack: 64 KiB, generous (the deepest test program uses under 4 KiB:
 * startup.c reports each one's use at exit); the heap (newlib's stdio
 * buffers) gets the RAM between .bss and the stack. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 64K;

ENTRY(reset_handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        *(.rodata*)
        . = ALIGN(4);
    } > CODE

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

    .data :
    {
        . = ALIGN(4);
        __data_start__ = .;
        *(.data*)
        . = ALIGN(4);
        __data_end__ = .;
    } > RAM AT > CODE
    __data_load__ = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        __bss_start__ = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(4);
        __bss_end__ = .;
    } > RAM

    /* newlib's _sbrk grows the heap from `end` up to the stack pointer */
    . = ALIGN(8);
    end = .;
    PROVIDE(_end = .);

    __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
    __stack_limit__ = __stack_top__ - STACK_SIZE;
    ASSERT(end <= __stack_limit__, "RAM: .data + .bss overlap the stack")
}

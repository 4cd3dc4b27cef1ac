from hwbc_cli.cli import main

main()

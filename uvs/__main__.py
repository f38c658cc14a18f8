from uvs.cli.commands import main

main()

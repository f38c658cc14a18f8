from uvs.cli import main

main()

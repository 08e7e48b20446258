from entryguide.cli import main

main()
